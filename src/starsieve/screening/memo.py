"""What the tries of one search share: the work a try would repeat, done once (screening/pool_search.py).

A pool search screens one catalog at several depths, and each try's catalog is the deepest one's stars to
its depth. So, exactly (not as approximations):

- the grid's fields of a shallower try (greedy-cover's incidence) are the deepest try's, restricted to its
  stars: whether a star lies in a field does not depend on the other stars;
- a certificate of a star set an earlier try certified is that certificate: it depends only on the stars
  (their ids and places), the field and the minimum asked;
- a certificate of a star set grown from the last one certified starts from that one's cells
  (:func:`~starsieve.sky.certificate.certify`'s ``grown_from``).

One memo lives for one search (or one repair): nothing is shared between builds or threads.
"""

from __future__ import annotations

import hashlib

import numpy as np

from ..sky.certificate import certify

__all__ = ["ScreenMemo"]


def fingerprint(catalog):
    """The stars of a catalog as a certificate sees them: their ids and places (bytes, order included)."""
    h = hashlib.sha256()
    for a in (catalog.id, catalog.ra_deg, catalog.dec_deg):
        h.update(np.ascontiguousarray(a).tobytes())
    return h.hexdigest()


class ScreenMemo:
    """The grid's fields and the certificates of one search (module doc)."""

    def __init__(self):
        self._fields = {}  # grid key -> (row -> index of the catalog it was made for, owner, star, n_fields)
        self._certs = {}  # (fingerprint, field key, min_stars) -> certificate
        self._cells = None  # (that key, Cells) of the last certificate made: what a grown set starts from

    def fields(self, catalog, key, compute):
        """(owner, star, n_fields) of ``catalog``'s grid ``key``: the first catalog's restricted to this one's
        stars when it holds every one of them (by id and place), else ``compute()``'s."""
        rows = list(zip(catalog.id.tolist(), catalog.ra_deg.tolist(), catalog.dec_deg.tolist()))
        hit = self._fields.get(key)
        if hit is not None:
            where, owner, star, n_fields = hit
            at = np.fromiter((where.get(r, -1) for r in rows), np.int64, len(rows))
            if at.size == 0 or at.min() >= 0:
                pos = np.full(len(where), -1, np.int64)
                pos[at] = np.arange(at.size)
                keep = pos[star] >= 0
                o, s = owner[keep], pos[star[keep]]
                if at.size > 1 and np.any(np.diff(at) < 0):  # another order: star indices ascend in a field again
                    order = np.lexsort((s, o))
                    o, s = o[order], s[order]
                return o, s, n_fields
        owner, star, n_fields = compute()
        if hit is None:
            self._fields[key] = ({r: i for i, r in enumerate(rows)}, owner, star, n_fields)
        return owner, star, n_fields

    def certify(self, catalog, sensor, k, grown_from_key=None):
        """(certificate, key) of ``catalog`` for ``sensor``'s true field and ``k``: the one made before for the
        same stars, or made now, from the cells of the certificate ``grown_from_key`` if that was the last one
        made (``catalog`` must then hold all of its stars)."""
        key = (fingerprint(catalog), (sensor.fov_x_deg, sensor.fov_y_deg, sensor.shape), int(k))
        if key not in self._certs:
            grown = self._cells[1] if self._cells is not None and self._cells[0] == grown_from_key else None
            cells = []
            self._certs[key] = certify(catalog, sensor, min_stars=k, grown_from=grown, cells_out=cells)
            self._cells = (key, cells[0])
        return self._certs[key], key
