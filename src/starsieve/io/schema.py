"""The shapes of the JSON files starsieve reads back (a build's ``report.json``, a frames truth file, the
comparison and identification records), checked with jsonschema before any value is used.

A file that passes its manifest's sha256 may still have been re-manifested by hand; what is read from it
must then be refused with one line, never reach the code as a wrong type. JSON's NaN and Infinity are
refused as they are parsed (jsonschema's bounds would let NaN through).

    doc = load_json(data, path, REPORT)      # StarsieveError: "path: at steps[2].stars: 'x' is not ..."
"""

from __future__ import annotations

import functools
import json

from ..errors import StarsieveError

__all__ = ["load_json", "unique_keys", "RepeatedKey", "REPORT", "TRUTH", "RECORD", "CAMERA"]


def _num(lo=None, hi=None, null=False):
    s = {"type": ["number", "null"] if null else "number"}
    if lo is not None:
        s["minimum"] = lo
    if hi is not None:
        s["maximum"] = hi
    return s


def _int(lo=None, hi=None, null=False):
    s = _num(lo, hi, null)
    s["type"] = ["integer", "null"] if null else "integer"
    return s


def _str(null=False, pattern=None):
    s = {"type": ["string", "null"] if null else "string"}
    if pattern:
        s["pattern"] = pattern
    return s


def _obj(required=(), **props):
    return {"type": "object", "required": list(required or props), "properties": props}


def _opt(**props):
    """An object whose ``props`` are each optional."""
    return {"type": "object", "required": [], "properties": props}


def _arr(items, min_items=0, max_items=None):
    s = {"type": "array", "items": items, "minItems": min_items}
    if max_items is not None:
        s["maxItems"] = max_items
    return s


SHA256 = _str(pattern="^[0-9a-f]{64}$")
RA = _num(0.0, 360.0)
DEC = _num(-90.0, 90.0)
COUNT = _int(0)
FIELD_SUMMARY = _obj(("min", "max", "mode", "mean", "sd"), min=COUNT, max=COUNT, mode=COUNT, mean=_num(0),
                     sd=_num(0), histogram=_arr(COUNT), share_below_31=_num(0, 1),
                     p_at_least_min_stars=_num(0, 1), fields=COUNT)
SENSOR = _obj(("fov_x_deg", "fov_y_deg", "mag_limit", "min_sep_deg", "stars_per_fov", "min_stars"),
              fov=_str(), shape={"enum": ["rectangle", "circle"]}, fov_x_deg=_num(1e-6, 180.0),
              fov_y_deg=_num(1e-6, 180.0), circumscribed_radius_deg=_num(0, 90), inscribed_radius_deg=_num(0, 90),
              diagonal_deg=_num(0, 180), mag_limit=_num(-2, 30), min_sep_deg=_num(0, 90),
              stars_per_fov=_int(1, 10 ** 6), min_stars=_int(1, 10 ** 6))
STEP = _obj(("name", "stars", "record", "fov"), name=_str(), stars=COUNT, record={"type": "object"},
            fov=_obj(("circumscribed", "inscribed", "rectangle"), circumscribed=FIELD_SUMMARY,
                     inscribed=FIELD_SUMMARY, rectangle=FIELD_SUMMARY),
            around=_obj((), circumscribed=COUNT, rectangle=COUNT), around_stars=_arr(_arr({"type": "number"}, 4, 4)),
            pair_database=_obj((), radius_deg=_num(0, 180), entries=COUNT, bytes_per_entry=COUNT, bytes=COUNT))
COVERAGE = _obj(("grid_deg", "rolls", "ra_deg", "dec_deg", "fewest_grid", "fewest", "holes"),
                grid_deg=_num(1e-6, 90), rolls=_int(1), boresights=COUNT, ra_deg=_arr(RA, 1), dec_deg=_arr(DEC, 1),
                fewest_grid=_arr(_arr(COUNT, 1), 1), fewest=COUNT, holes=COUNT,
                worst=_arr(_arr({"type": "number"})))
ROUND = _obj(("round", "mag_limit", "stars", "fewest_in_sampled_field"), round=_int(1), mag_limit=_num(-2, 30),
             stars=_arr(COUNT, 1), fewest_in_sampled_field=COUNT, fields_below_min_stars=COUNT)
WORST = _obj(("ra_deg", "dec_deg", "roll_deg", "bound"), ra_deg=RA, dec_deg=DEC, roll_deg=_num(-720, 720),
             bound=COUNT, rho_deg=_num(0, 90))
CERTIFICATE = _obj(("min_stars", "cell_deg", "finest_deg", "levels", "cells", "certified_min", "passes", "holes",
                    "worst"), min_stars=_int(1), cell_deg=_num(1e-9, 90), finest_deg=_num(1e-9, 90),
                   levels=_arr(_obj(("cell_deg", "cells", "rho_max_deg"), cell_deg=_num(0), cells=COUNT,
                                    rho_max_deg=_num(0))),
                   cells=COUNT, certified_min=COUNT, passes={"type": "boolean"}, holes=COUNT, worst=_arr(WORST),
                   hole_cells=_arr(_arr({"type": "number"}, 5, 5)))

#: A build's ``report.json``: what ``report``, ``export``, ``stats``, ``certify``, ``simulate`` and ``solve`` read.
REPORT = _obj(
    ("parameters", "input", "sensor", "rounds", "steps", "coverage", "outputs"),
    parameters=_obj(("catalog", "seed"), catalog=_str(), seed=_int(0), method=_str(), fov=_str(),
                    columns=_str(null=True), ra_unit={"enum": ["deg", "hours"]},
                    source_epoch_yr=_num(1900, 2100, null=True), epoch_yr=_num(1900, 2100),
                    stats_samples=_int(1), boresight_deg=_arr(_num(-90, 360), 2, 2),
                    pool_mag=_num(-2, 30, null=True), mag_limit=_num(-2, 30, null=True)),
    versions={"type": "object", "additionalProperties": _str()},
    input=_obj(("source", "sha256", "stars"), source=_str(), sha256=SHA256, stars=COUNT,
               epoch_yr=_num(1900, 2100), notes=_arr({"type": "object"})),
    sensor=SENSOR,
    rounds=_arr(ROUND, 1),
    steps=_arr(STEP, 1),
    coverage=COVERAGE,
    partitions=_obj(("rows",), parameters={"type": "object"}, rows=_arr(_obj(("partition", "cells"),
                                                                             partition=_str(), cells=COUNT)),
                    claims=_arr(_obj(("claim", "holds"), claim=_str(), holds={"type": "boolean"}))),
    boresights=_obj(("total", "ra_deg", "dec_deg"), total=COUNT, ra_deg=_arr(RA), dec_deg=_arr(DEC)),
    outputs=_obj(("catalog.csv",), **{"catalog.csv": _obj(("stars", "sha256", "epoch_yr"), stars=COUNT,
                                                           sha256=SHA256, epoch_yr=_num(1900, 2100))}),
    certificate=CERTIFICATE,
    mesh=_obj(("level", "ra_deg", "dec_deg", "codes"), level=_int(1, 6), ra_deg=_arr(_arr(_num(0, 360), 3, 3)),
              dec_deg=_arr(_arr(DEC, 3, 3)), codes=_arr(_arr(_int(0), 3, 3))),
)

_PP = _arr(_num(-65536, 65536), 2, 2)
#: A camera's model as a record holds it (:meth:`starsieve.camera.Camera.record`).
CAMERA_RECORD = _obj(("width_px", "height_px", "focal_px"), width_px=_int(16, 65536), height_px=_int(16, 65536),
                     focal_px=_num(1.0, 1e7), principal_point_px=_PP, k1=_num(-1, 1), k2=_num(-10, 10),
                     fov_x_deg=_num(0, 180), fov_y_deg=_num(0, 180),
                     band=_opt(system={"enum": ["V, B-V", "G, BP-RP"]}, zero_point=_num(-100, 100),
                               color_term=_num(-5, 5), mean_bv=_num(-2, 10)),
                     detection_limit_mag=_num(-2, 30), detection_width_mag=_num(0, 5), centroid_noise_px=_num(0, 50),
                     psf_sigma_px=_num(0.1, 50))

#: ``FRAMES.truth.json``, beside a simulated frames CSV.
TRUTH = _obj(
    ("format", "version", "camera", "detection", "centroids_sha256", "frame_truth"),
    format={"const": "starsieve frames truth"},
    version=_int(1),
    camera=CAMERA_RECORD,
    detection=_obj((), mag_noise=_num(0, 2), false_stars=_num(0, 1000), blend_px=_num(0, 100)),
    centroids_sha256=SHA256,
    seed=_int(0, null=True),
    truth_stars=COUNT,
    frame_truth=_arr(_obj(("frame", "ra_deg", "dec_deg", "roll_deg", "ids"), frame=_int(0, 10 ** 9), ra_deg=RA,
                          dec_deg=DEC, roll_deg=_num(-720, 720), ids=_arr(COUNT),
                          blends={"type": "object", "additionalProperties": _arr(COUNT)}), 1),
)
TRUTH["properties"]["detection"]["additionalProperties"] = False

_NUMS = _arr({"type": "number"})
#: ``camera.json`` (format "starsieve camera", version 1; :mod:`starsieve.camera.file` says what each key
#: means): what every command given ``--camera`` reads, and the report draws.
CAMERA = _obj(
    ("format", "version", "width_px", "height_px", "focal_px", "principal_point_px", "k1", "k2", "band",
     "detection_limit_mag", "detection_width_mag", "centroid_noise_px"),
    format={"const": "starsieve camera"}, version={"const": 1, "type": "integer"},
    width_px=_int(16, 65536), height_px=_int(16, 65536), focal_px=_num(1.0, 1e7),
    principal_point_px=_arr(_num(-65536, 65536), 2, 2), k1=_num(-1.0, 1.0), k2=_num(-10.0, 10.0),
    sigma={"type": "object", "additionalProperties": _num(0)},
    fov_x_deg=_num(0, 180), fov_y_deg=_num(0, 180),
    band=_obj(("zero_point", "color_term"), zero_point=_num(-100, 100), color_term=_num(-5, 5),
              mean_bv=_num(-2, 10), system={"enum": ["V, B-V", "G, BP-RP"]}, sigma_zero_point=_num(0),
              sigma_color_term=_num(0), rms_mag=_num(0), stars=COUNT, stars_clipped=COUNT,
              stars_without_color=COUNT, detection_limit_note=_str()),
    detection_limit_mag=_num(-2, 30), detection_width_mag=_num(0, 5), centroid_noise_px=_num(0, 50),
    psf_sigma_px=_num(0.1, 50),
    fit=_opt(terms=_arr({"enum": ["k1", "k2"]}), rms_pinhole_px=_num(0), rms_px=_num(0), matches=COUNT,
             images=COUNT, unsolved=_arr({"type": "object"})),
    images=_arr(_obj(("image", "ra_deg", "dec_deg", "roll_deg", "matches", "rms_px"), image=_str(), sha256=SHA256,
                     ra_deg=RA, dec_deg=DEC, roll_deg=_num(-720, 720), matches=COUNT, rms_px=_num(0))),
    catalog=_opt(source=_str(), sha256=_str(), stars=COUNT),
    calibration=_obj(("residuals", "photometry", "detection"),
                     residuals=_obj(("image", "x", "y", "dx", "dy"), image=_arr(COUNT), x=_NUMS, y=_NUMS, dx=_NUMS,
                                    dy=_NUMS),
                     photometry=_obj(("band_mag", "inst_minus_v", "bv"), band_mag=_NUMS, inst_minus_v=_NUMS,
                                     bv=_arr(_num(null=True))),
                     detection=_obj(("band_mag", "found", "bin_mag", "bin_share"), band_mag=_NUMS,
                                    found=_arr({"type": "boolean"}), bin_mag=_arr({"type": "number"}, 1),
                                    bin_share=_arr(_num(0, 1, null=True), 1))),
    versions={"type": "object", "additionalProperties": _str()},
)
# the report draws a calibration's points with the fit's RMS and the band's: a file with points has them
CAMERA["dependentSchemas"] = {"calibration": {"required": ["fit"], "properties": {
    "fit": {"required": ["rms_px"]}, "band": {"required": ["rms_mag"]}}}}

#: ``compare.json`` and ``identify.json``: records a report draws; their tables are checked where drawn.
RECORD = _obj(("parameters",), parameters={"type": "object"})


def _refuse_constant(name):
    raise ValueError(f"{name} is not a JSON number")


class RepeatedKey(ValueError):
    """An object of a JSON file names a key twice (json.loads would keep the last silently)."""


def unique_keys(pairs):
    """json's object_pairs_hook: the object, refused when it names a key twice."""
    out = {}
    for key, value in pairs:
        if key in out:
            raise RepeatedKey(f"the key {key[:40]!r} appears twice in one object")
        out[key] = value
    return out


# "integer" is a JSON number written without a fraction or exponent (1, not 1.0): jsonschema's own would take
# 1.0, and a file that says version 1.0 was not written by starsieve
@functools.cache
def _strict():
    """The validator class (jsonschema imported when a file is first checked, not with the package)."""
    import jsonschema

    return jsonschema.validators.extend(
        jsonschema.Draft202012Validator,
        type_checker=jsonschema.Draft202012Validator.TYPE_CHECKER.redefine(
            "integer", lambda _checker, x: isinstance(x, int) and not isinstance(x, bool)))


def _where(path_parts):
    out = ""
    for p in path_parts:
        out += f"[{p}]" if isinstance(p, int) else (f".{p}" if out else str(p))
    return out or "the top level"


def load_json(data, path, schema):
    """``data`` (bytes) parsed as JSON and checked against ``schema``; a :class:`StarsieveError` naming the file,
    the place in it and the bad value otherwise."""
    try:
        doc = json.loads(data, parse_constant=_refuse_constant, object_pairs_hook=unique_keys)
    except RecursionError:
        raise StarsieveError(f"{path}: nested too deeply to be a starsieve file") from None
    except RepeatedKey as exc:
        raise StarsieveError(f"{path}: {exc}") from None
    except (ValueError, UnicodeDecodeError) as exc:
        raise StarsieveError(f"{path}: not valid JSON ({exc})") from None
    want = schema.get("properties", {}).get("format", {}).get("const")
    if want is not None and not (isinstance(doc, dict) and doc.get("format") == want):
        what = f"its format is {str(doc.get('format'))[:40]!r}" if isinstance(doc, dict) else "not a JSON object"
        raise StarsieveError(f"{path}: not a {want} file ({what})")
    try:
        import jsonschema.exceptions

        error = jsonschema.exceptions.best_match(_strict()(schema).iter_errors(doc))
    except RecursionError:
        raise StarsieveError(f"{path}: nested too deeply to be a starsieve file") from None
    if error is not None:
        value = repr(error.instance)
        value = value if len(value) <= 60 else value[:57] + "..."
        raise StarsieveError(f"{path}: at {_where(error.absolute_path)}: {value} is not what it should be "
                             f"({error.validator}: {str(error.validator_value)[:60]})")
    return doc
