"""``starsieve export`` and ``starsieve check-image``."""

from __future__ import annotations

from ..errors import StarsieveError


def _build_dir(path):
    """(catalog, sensor, provenance) of a ``starsieve build --out`` directory."""
    import json
    from pathlib import Path

    from ..io.readers.csvfile import read_csv
    from ..sensor import Sensor

    d = Path(path)
    cat_path, rep_path = d / "catalog.csv", d / "report.json"
    for p in (cat_path, rep_path):
        if not p.is_file():
            raise StarsieveError(f"{p}: not found (make it with: starsieve build --out {path})")
    try:
        rep = json.loads(rep_path.read_text())
        sen, inp = rep["sensor"], rep["input"]
        epoch = rep["outputs"]["catalog.csv"]["epoch_yr"]
        sensor = Sensor(fov_x_deg=sen["fov_x_deg"], fov_y_deg=sen["fov_y_deg"], shape=sen["shape"],
                        mag_limit=sen["mag_limit"], min_sep_deg=sen["min_sep_deg"],
                        stars_per_fov=sen["stars_per_fov"], min_stars=sen["min_stars"])
    except (ValueError, KeyError, TypeError) as exc:
        raise StarsieveError(f"{rep_path}: not a starsieve build report ({type(exc).__name__}: {exc})") from None
    cat = read_csv(cat_path, epoch_yr=epoch)
    name = str(rep.get("parameters", {}).get("catalog", ""))
    return cat, sensor, {"source": inp.get("source", ""), "sha256": inp.get("sha256", ""), "name": name}


def cmd_export(args):
    from pathlib import Path

    from ..io.export.formats import export_files
    from ..io.export.image import HEADER_SIZE
    from ..sky.mesh import MAX_LEVEL, auto_level
    from ..io.outputs import write_files

    cat, sensor, prov = _build_dir(args.dir)
    level = args.level or auto_level(len(cat), sensor.circumscribed_radius_deg)
    if not 1 <= level <= min(MAX_LEVEL, 12):
        raise StarsieveError(f"--level = {level} is out of range [1, 12]")
    out = Path(args.out)
    name = out.name if args.format != "c-header" else out.name.removesuffix(".c").removesuffix(".h")
    files = export_files(args.format, cat, sensor, prov, name, level)
    write_files(out.parent if str(out.parent) else ".", files)
    for fname, data in files.items():
        print(f"wrote {out.parent / fname} ({len(data)} bytes)")
    if args.format == "binary":
        per_star = (len(files[name]) - HEADER_SIZE - 4) / max(len(cat), 1)
        print(f"image: {len(cat)} stars, mesh level {level} ({8 * 4 ** (level - 1)} cells), 16-byte records + "
              f"8-byte ids; {per_star:.2f} bytes per star with the cell table")
    elif args.format == "c-header":
        print(f"image: {len(cat)} stars, mesh level {level}")
    return 0


def cmd_check_image(args):
    from pathlib import Path

    from ..io.export.image import check_image

    p = Path(args.file)
    if not p.is_file():
        raise StarsieveError(f"{p}: not found")
    data = p.read_bytes()
    status, message, h = check_image(data)
    if status != 0:
        print(f"{p}: bad image: {message} (status {status})")
        return 1
    per_star = (h["size"] - 164) / max(h["stars"], 1)  # all but the header and the CRC
    print(f"{p}: good image, {h['size']} bytes ({per_star:.2f} bytes per star with cells and ids), CRC-32 ok")
    print(f"  stars {h['stars']}, mesh level {h['level']} ({h['cells']} cells), epoch {h['epoch_yr']:.2f}")
    print(f"  sensor {h['fov_x_deg']:g}x{h['fov_y_deg']:g} deg (radius {h['radius_deg']:.4f}), "
          f"V <= {h['mag_limit']:.2f}, min sep {h['min_sep_deg']:g} deg, N_B {h['stars_per_fov']}, "
          f"min stars {h['min_stars']}")
    print(f"  source {h['source_name'] or '-'}, sha256 {h['source_sha256'].hex()}")
    return 0
