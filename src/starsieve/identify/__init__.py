"""Identification: simulated star-sensor frames, lost-in-space solvers, and their scores.

camera.py    the pinhole camera and the attitude convention shared by every part
simulate.py  frames from the full source catalog (detection, noise, blends, false stars)
frames.py    frame files: frame,x,y,mag CSV and the truth JSON beside a simulated one
attitude.py  attitude from matched vectors (SVD), boresight and roll of an attitude
matcher.py   the built-in lost-in-space matcher (k-vector pairs, pyramid, verification)
solvers.py   the SOLVERS table: builtin, tetra3rs, cedar-solve, behind one Solver API
score.py     results against truth: availability, false identifications, errors, times
rank.py      catalogs ranked by what they identify, with sweeps
"""
