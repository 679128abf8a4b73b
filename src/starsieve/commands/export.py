"""``starsieve export`` and ``starsieve check-image``."""

from __future__ import annotations

import math
import os
import re
import stat
from pathlib import Path

from ..errors import StarsieveError
from ..numbers import parse_float
from ..io.export.formats import FORMATS, export_files
from ..identify.flight import FLIGHT_MAGIC, FLIGHT_VERSION, check_flight
from ..io.export.image import HEADER_SIZE, check_image, decode_image
from ..io.rundir import check_output_file, open_run, write_files
from ..sky.mesh import auto_level, caps_level, n_cells
from .common import require


def cmd_export(args):
    fmt = FORMATS[args.format]
    if fmt.needs:
        require(fmt.needs[0], fmt.needs[1], f"{args.format} export")
    out = Path(args.out)
    name = out.name
    if args.format == "c-header":
        name = name.removesuffix(".c").removesuffix(".h")
        if not name or not re.fullmatch(r"[A-Za-z0-9_.+-]+", name):
            raise StarsieveError(f"--out = {str(out)!r}: a C header's file name is written into its .c file's "
                                 "#include: give one of ASCII letters, digits and _ . + -")
        for suffix in (".c", ".h"):
            check_output_file(out.with_name(name + suffix), inputs=[args.dir])
    else:
        check_output_file(out, inputs=[args.dir])
    if args.level is not None and not fmt.uses_level:
        raise StarsieveError(f"--level applies to the binary and c-header formats, not {args.format}")
    if (args.pairs or args.pair_range or args.caps) and not fmt.uses_level:
        raise StarsieveError(f"--pairs and --caps apply to the binary and c-header formats, not {args.format}")
    pair_range = _pair_range(args.pair_range) if args.pair_range else None
    build = open_run(args.dir, "build")
    cat, sensor = build.catalog, build.sensor
    if args.format == "flight":
        return _export_flight(build, out, name)
    level = args.level or auto_level(len(cat), sensor.circumscribed_radius_deg)
    pairs = caps = None
    if args.pairs or pair_range or args.caps:  # the cell caps come with the pair section (version 3)
        pairs = pair_range or (0.0, sensor.diagonal_deg)
    if args.caps:
        caps = caps_level(sensor.circumscribed_radius_deg, coarse=True) if args.caps == "auto" else args.caps
    files = export_files(args.format, cat, sensor, build.provenance, name, level, pairs=pairs, caps=caps)
    write_files(out.parent if str(out.parent) else ".", files)
    for fname, data in files.items():
        print(f"wrote {out.parent / fname} ({len(data)} bytes)")
    if args.format == "binary":
        data = files[name]
        per_star = (len(data) - HEADER_SIZE - 4) / max(len(cat), 1)
        print(f"image: {len(cat)} stars, mesh level {level} ({n_cells(level)} cells), 16-byte records + "
              f"8-byte ids; {per_star:.2f} bytes per star with all its tables")
        if pairs is not None:
            h, arrays = decode_image(data)
            print(f"pair section: {len(arrays['pairs'])} pairs from {pairs[0]:g} to {pairs[1]:.4f} deg, "
                  f"{len(arrays['kvector']) - 1} k-vector bins; image {len(data)} bytes ({len(data) / 1024:.0f} KiB)")
            if caps is not None:
                print(f"cell-cap section: mesh level {caps} ({len(arrays['cap_start']) - 1} cells), "
                      f"{len(arrays['cap_entries'])} entries, cones up to {h['cap_radius_deg']:.4f} deg")
    elif args.format == "c-header":
        print(f"image: {len(cat)} stars, mesh level {level}")
    return 0


def _export_flight(build, out, name):
    """export --format flight: the build's flight image (identify.flight), searched as solve searches a
    build with no field given (its range, from the build's field to its --fov-max), on its detector's width."""
    from ..identify.flight import flight_of_build

    data = flight_of_build(build.catalog, build.verify, build.sensor, build.report["parameters"],
                           (build.report.get("verification") or {}).get("mag_limit"))
    write_files(out.parent if str(out.parent) else ".", {name: data})
    print(f"wrote {out} ({len(data)} bytes)")
    _print_flight(check_flight(data)[2])
    return 0


def _print_flight(f):
    """check-image's and export's lines of a flight image's parts."""
    nav = f["nav"]
    print(f"  navigation image: {nav['stars']} stars, {nav['pairs']} pairs to {nav['pair_max_deg']:.4f} deg, "
          f"{nav['size']} bytes")
    print(f"  fields served: {f['fov_min_deg']:.4f} to {f['fov_max_deg']:.4f} deg across")
    if f["tier"] is not None:
        print(f"  verification tier: {f['tier_stars']} stars to {f['tier_mag_limit']:.2f}, {f['tier']['size']} "
              "bytes")
    else:
        print("  verification tier: none")
    if f["patterns"]:
        print(f"  pattern table: {f['patterns']} patterns in 2^{f['pattern_bits']} slots ({20 << f['pattern_bits']} "
              f"bytes), longest run {f['longest_run']}")
    else:
        print("  pattern table: none (the field is known: the pair search)")


def _pair_range(text):
    parts = text.split(",")
    try:
        lo, hi = (parse_float(x) for x in parts)
    except ValueError:
        raise StarsieveError(f"--pair-range = {text!r} is not MIN,MAX in degrees (e.g. 0,21.1)") from None
    if not (math.isfinite(lo) and math.isfinite(hi) and 0.0 <= lo < hi <= 180.0):
        raise StarsieveError(f"--pair-range = {text!r}: need 0 <= MIN < MAX <= 180")
    return lo, hi


def cmd_check_image(args):
    p = Path(args.file)
    try:
        st = os.stat(p)
    except OSError as exc:
        print(f"{p}: bad image: cannot read: {exc.strerror}")
        return 1
    if not stat.S_ISREG(st.st_mode):
        kind = "a directory" if stat.S_ISDIR(st.st_mode) else "not a regular file"
        print(f"{p}: bad image: {kind}")
        return 1
    if st.st_size > 1 << 32:
        print(f"{p}: bad image: {st.st_size} bytes, more than an image's u32 size can say")
        return 1
    try:
        data = p.read_bytes()
    except OSError as exc:
        print(f"{p}: bad image: cannot read: {exc.strerror}")
        return 1
    if data[:8] == FLIGHT_MAGIC:
        status, message, f = check_flight(data)
        if status != 0:
            print(f"{p}: bad flight image: {message} (status {status})")
            return 1
        print(f"{p}: good flight image, format version {FLIGHT_VERSION}, {f['size']} bytes, CRC-32 ok")
        _print_flight(f)
        return 0
    status, message, h = check_image(data)
    if status != 0:
        print(f"{p}: bad image: {message} (status {status})")
        return 1
    per_star = (h["size"] - 164) / max(h["stars"], 1)  # all but the header and the CRC (of version 1)
    print(f"{p}: good image, format version {h['version']}, {h['size']} bytes ({per_star:.2f} bytes per star with "
          f"all its tables), CRC-32 ok")
    print(f"  stars {h['stars']}, mesh level {h['level']} ({h['cells']} cells), epoch {h['epoch_yr']:.2f}")
    print(f"  sensor {h['fov_x_deg']:g}x{h['fov_y_deg']:g} deg (radius {h['radius_deg']:.4f}), "
          f"V <= {h['mag_limit']:.2f}, min sep {h['min_sep_deg']:g} deg, N_B {h['stars_per_fov']}, "
          f"min stars {h['min_stars']}")
    if h["version"] >= 2:
        print(f"  pair section: {h['pairs']} pairs from {h['pair_min_deg']:g} to {h['pair_max_deg']:.4f} deg, "
              f"{h['pair_bins']} k-vector bins")
    if h["version"] >= 3:
        print(f"  cell-cap section: mesh level {h['cap_level']} ({h['cap_cells']} cells), {h['cap_entries']} entries, "
              f"cones up to {h['cap_radius_deg']:.4f} deg")
    name = h["source_name"]
    name = name.decode("ascii", "backslashreplace") if isinstance(name, bytes) else name
    print(f"  source {name.encode('unicode_escape').decode('ascii') or '-'}, sha256 {h['source_sha256'].hex()}")
    return 0
