"""How much the tie order decides: steps 2 and the exact set with catalog ids as given and reversed.

Stars of equal magnitude are ordered by id (lower first) in every step; this prints the counts the
README's "Ties" paragraph quotes, from the catalogs of ../shared/data (or $STARSIEVE_DATA):

    python scripts/tie_order.py
"""

import starsieve
from starsieve.screening.steps import close_pairs, magnitude_limit

sensor = starsieve.Sensor()
print("catalog    ids        fainter-of-pair  greedy  exact")
for name in ("bsc5", "hipparcos"):
    cat = starsieve.propagate(starsieve.load_catalog(name), 2000.0)
    for label, ids in (("as given", cat.id), ("reversed", cat.id.max() + 1 - cat.id)):
        base = magnitude_limit(cat.replace(id=ids), sensor.mag_limit).catalog
        pairs = {p: close_pairs(base, sensor.min_sep_deg, p).catalog for p in ("fainter-of-pair", "greedy")}
        exact = starsieve.select("exact", pairs["fainter-of-pair"], sensor).catalog
        print(f"{name:<10} {label:<10} {len(pairs['fainter-of-pair']):>15} {len(pairs['greedy']):>7} {len(exact):>6}")
