"""Experiment records (materials/experiments/*.json, format in its README): read, resolve, validate."""
from pathlib import Path

import numpy as np
import pandas as pd

from materials import params, schema
from materials.errors import ConfigError, require_number
from materials.schema import SAFE_NAME, anything, flag, integer, list_of, map_of, nullable, number, obj, optional, safe_name, text
from postprocess.features import FEATURES, INDICATORS, feature_of, initial_stiffness, label_of

ROOT = Path(__file__).resolve().parent.parent
RECORDS = ROOT / "materials" / "experiments"
MATERIAL_QUANTITIES = ("fc", "E", "nu", "friction", "ft")
VALUE_RANGES = {   # what a measured value may be, in the units of postprocess.features.FEATURES (E: 1e4 N/mm2, Table 2)
    "initial_stiffness": (0.0, 1e6), "plate_stiffness": (0.0, 1e6), "onset_tau": (0.0, 100.0), "peak_tau": (0.0, 100.0), "gamma_peak": (0.0, 1e5),
    "softening_disp": (0.0, 100.0), "residual": (0.0, 2.0), "outside_fraction": (0.0, 1.0), "bending_first": (0.0, 1.0),
    "band_offset": (-1000.0, 1000.0), "band_angle": (-90.0, 90.0),
    "prepeak_height": (0.0, 1000.0),
    "peak_travel": (0.0, 100.0),
    "travel_ratio": (1.0, 1000.0),
    "upper_share": (0.0, 1.0), "shear_share": (0.0, 1.0), "lower_share": (0.0, 1.0), "upper_share_end": (0.0, 1.0),
    "shear_share_end": (0.0, 1.0), "lower_share_end": (0.0, 1.0), "plate_share": (0.0, 1.0), "plate_cracking": (0.0, 1.0),
    "failure_outside": (0.0, 1.0),
    "tension_onset": (0.0, 1.0), "tension_stiffness": (0.0, 1e6),
    "fc": (0.0, 200.0), "E": (0.0, 100.0), "nu": (0.0, 0.5), "friction": (0.0, 5.0), "ft": (0.0, 50.0)}


def _paper_value(ref, source, field):
    node = params.paper_facts()
    for part in ref.split("/"):
        if not isinstance(node, dict) or part not in node:
            raise ConfigError(source, field, f"a path into materials/paper.json (no '{part}' in '{ref}')", ref)
        node = node[part]
    return node.get("value") if isinstance(node, dict) else node


MEASURED_SCHEMA = {"value": optional(number()), "ref": optional(text()), "unit": optional(text()),
                   "how": optional(text()), "noise": optional(number(0.0, lo_open=True)),
                   "noise_rel": optional(number(0.0, 1.0, lo_open=True)),
                   # of the record's specimens, how many have this quantity (a band some did not form)
                   "specimens": optional(integer(1, 1000)),
                   # a yes or no seen in the test's specimens, not one specimen's outcome (README: a qualitative observation)
                   "qualitative": optional(flag, False)}
CURVE_SCHEMA = {"file": safe_name, "x": text(("gamma",)), "y": text(("tau",)), "how": optional(text()),
                "noise_rel": number(0.0, 1.0, lo_open=True)}   # of the peak, strain at peak and stiffness it gives


def measured_quantity(v, src, field):
    """A measured quantity: a material one, a regime feature, or a feature on a further specimen (feature@label)."""
    label = label_of(v) if isinstance(v, str) else None
    if not isinstance(v, str) or not (v in MATERIAL_QUANTITIES or v in FEATURES
                                      or (label and feature_of(v) in FEATURES and SAFE_NAME.match(label))):
        raise ConfigError(src, field, f"one of {list(FEATURES) + list(MATERIAL_QUANTITIES)}, or a feature@label of a further specimen", v)
    return v


RECORD_SCHEMA = {
    "name": safe_name,
    "specimen": text(),                     # the specimen config the experiment corresponds to
    "material_set": text(),
    "sigma_n": number(0.0, 20.0),           # lateral compression across the shear plane, N/mm2
    "measured": map_of(measured_quantity, obj(MEASURED_SCHEMA)),
    "curves": list_of(obj(CURVE_SCHEMA), 0, 10),
    # how many specimens the values are the mean of (their scatter is then part of the values' uncertainty)
    "specimens": optional(nullable(integer(1, 1000)), None),
    # the real set-up's difference from the specimen config, known but kept from the diagnosis: only a scorer reads it
    "withheld": optional(nullable(obj({"specimen": map_of(text(), anything), "source": text()})), None),
}


def record_path(name_or_path):
    """A record by name (materials/experiments/<name>.json) or by path."""
    p = Path(name_or_path)
    if p.suffix == ".json":
        return p
    if not isinstance(name_or_path, str) or not SAFE_NAME.match(name_or_path):
        raise ConfigError("experiment record", "name", "a record name (letters, digits, '.', '_', '-') or a .json path", name_or_path)
    known = sorted(q.stem for q in RECORDS.glob("*.json"))
    if name_or_path not in known:
        raise ConfigError("experiment record", "name", f"one of {known} (materials/experiments/) or a .json path", name_or_path)
    return RECORDS / f"{name_or_path}.json"


def read_curve(csv, src, field):
    """A gamma-tau curve: numbers only, no gaps, at least 3 rows, gamma not decreasing."""
    try:
        df = pd.read_csv(csv)
    except (OSError, pd.errors.ParserError, pd.errors.EmptyDataError, UnicodeDecodeError) as e:
        raise ConfigError(src, field + ".file", f"a readable CSV beside the record ({e.__class__.__name__})", str(csv)) from None
    for col in ("gamma", "tau"):
        if col not in df.columns:
            raise ConfigError(str(csv), col, f"a column of the curve (columns: {list(df.columns)})")
        v = pd.to_numeric(df[col], errors="coerce").to_numpy(float)
        if len(v) < 3 or not np.all(np.isfinite(v)):
            raise ConfigError(str(csv), col, "at least 3 rows of finite numbers (no gaps, NaN or text)")
        df[col] = v
    lo, hi = VALUE_RANGES["peak_tau"]
    if np.any(df["tau"].to_numpy() < lo) or np.any(df["tau"].to_numpy() > hi):   # N/mm2, as the record's peak_tau
        raise ConfigError(str(csv), "tau", f"shear stresses in [{lo:g}, {hi:g}] N/mm2")
    if np.any(np.diff(df["gamma"].to_numpy()) < 0):
        raise ConfigError(str(csv), "gamma", "sorted: not decreasing from row to row")
    return df


def load_record(name_or_path):
    """-> dict(name, material_set, sigma_n, values {q: value}, noise {q: sd}, how {q: text},
    specimens (how many the values are the mean of), specimens_of {q: fewer, where a quantity says so},
    and where the record states any, qualitative [q, ...], its qualitative observations)."""
    path = record_path(name_or_path)
    src = str(path)
    d = schema.load(path, RECORD_SCHEMA)
    params.named_set(d["material_set"], src, "material_set")
    if not (ROOT / d["specimen"]).is_file():   # a diagnosis and a determination build their specimen from it
        raise ConfigError(src, "specimen", "a specimen config of the package (a path from its root)", d["specimen"])
    withheld_set_up(d, src)
    values, noise, how = {}, {}, {}
    for q, m in d["measured"].items():
        field = f"measured.{q}"
        if "value" not in m and "ref" not in m:
            raise ConfigError(src, field, "an object with 'value' or 'ref' (a 'value' beside a 'ref' is read from that source)")
        if "ref" in m:
            _paper_value(m["ref"], src, field + ".ref")     # the source must exist
        if "noise" in m and "noise_rel" in m:
            raise ConfigError(src, field, "an object with at most one of 'noise' or 'noise_rel'")
        v = m["value"] if "value" in m else _paper_value(m["ref"], src, field + ".ref")
        values[q] = require_number(src, field + (".value" if "value" in m else ".ref"), v, *VALUE_RANGES[feature_of(q)])
        if "noise" in m:
            noise[q] = m["noise"]
        elif "noise_rel" in m:
            noise[q] = m["noise_rel"] * abs(values[q])
            if noise[q] <= 0:
                raise ConfigError(src, field + ".noise_rel", "a noise > 0: a relative noise of a zero value is zero", m["noise_rel"])
        elif feature_of(q) in FEATURES:   # the diagnosis weighs each compared quantity by its noise
            raise ConfigError(src, field + ".noise", "present: a measurement uncertainty > 0 (or 'noise_rel')")
        else:
            noise[q] = 0.0
        lo, hi = VALUE_RANGES[feature_of(q)]
        if noise[q] > hi - lo:   # wider than every value the quantity can take: the measurement says nothing
            raise ConfigError(src, field + (".noise" if "noise" in m else ".noise_rel"),
                              f"a noise at most the span of the quantity's values ({hi - lo:g})", noise[q])
        how[q] = m.get("how", "")
        if "specimens" in m and m["specimens"] > (d.get("specimens") or 1):
            raise ConfigError(src, field + ".specimens", f"at most the record's specimens ({d.get('specimens') or 1})", m["specimens"])
        if m["qualitative"]:
            qualitative(q, m, values[q], src, field)
    for j, c in enumerate(d["curves"]):
        df = read_curve(path.parent / c["file"], src, f"curves[{j}]")
        tau, gam = df["tau"].to_numpy(float), df["gamma"].to_numpy(float)
        ip = int(np.argmax(tau))
        given = {"peak_tau": float(tau[ip]), "gamma_peak": float(gam[ip]) * 1e6,
                 "initial_stiffness": initial_stiffness(pd.DataFrame({"tau": tau * 1e6, "gamma": gam}))}
        for q, v in given.items():
            if q not in values and np.isfinite(v):   # a value the record states itself wins
                values[q], noise[q], how[q] = v, c["noise_rel"] * abs(v), c.get("how", f"from {c['file']}")
    out = {"name": d["name"], "material_set": d["material_set"], "sigma_n": d["sigma_n"],
           "specimen": d["specimen"], "values": values, "noise": noise, "how": how, "path": src,
           "specimens": d.get("specimens"),
           "specimens_of": {q: m["specimens"] for q, m in d["measured"].items() if "specimens" in m}}
    seen = [q for q, m in d["measured"].items() if m["qualitative"]]
    if seen:   # only where stated, so that a record without them keys its determination by its values alone
        out["qualitative"] = seen
    return out


def qualitative(q, m, value, src, field):
    """A qualitative observation is a yes (1) or no (0) of an indicator feature, over all the specimens seen."""
    if feature_of(q) not in INDICATORS:
        raise ConfigError(src, field + ".qualitative", f"true only for a yes-or-no feature, one of {list(INDICATORS)}", q)
    if value not in (0.0, 1.0):
        raise ConfigError(src, field + ".value", "1 (seen) or 0 (not seen) for a qualitative observation", value)
    if "specimens" in m:
        raise ConfigError(src, field + ".specimens", "absent beside 'qualitative': the observation does not say how many specimens showed it", m["specimens"])


def withheld_set_up(d, src):
    """The fields a record's real set-up differs by ({} if none): each a field of its specimen config."""
    w = (d.get("withheld") or {}).get("specimen", {})
    known = schema.read_json(ROOT / d["specimen"]) if w else {}   # read only for a record that withholds
    for k in w:
        if k.startswith("_") or k not in known:
            raise ConfigError(src, f"withheld.specimen.{k}", f"a field of {d['specimen']}", k)
    return w


def withheld_of(name_or_path):
    """What a record's set-up withholds from the diagnosis: for scoring a verdict, never for making one."""
    path = record_path(name_or_path)
    return withheld_set_up(schema.load(path, RECORD_SCHEMA), str(path))


def paper_records():
    return [load_record(p) for p in sorted(RECORDS.glob("paper-*.json"))]


NEEDED = {"peak_tau": "peak_tau", "mu": "friction", "ft": "ft"}   # quantity -> the record's field


def targets_of(rec):
    """The record's three macro values and their noise (sd); a missing one names the field. A
    friction slope of 0 (the record schema's least) is a measurement, out of reach of the model
    (search), a shear or tensile strength of 0 is not."""
    if rec["sigma_n"] != 0.0:
        raise ConfigError(rec["path"], "sigma_n", "0: the determination's shear strength is the one without lateral stress",
                          rec["sigma_n"])
    t, noise = {}, {}
    for q, field in NEEDED.items():
        if field not in rec["values"]:
            raise ConfigError(rec["path"], f"measured.{field}", "present: the determination targets it")
        t[q], noise[q] = rec["values"][field], rec["noise"].get(field, 0.0)
        if t[q] <= 0 and q != "mu":
            raise ConfigError(rec["path"], f"measured.{field}", "a value > 0: the determination fits its logarithm", t[q])
        if noise[q] <= 0:
            raise ConfigError(rec["path"], f"measured.{field}.noise", "a measurement uncertainty > 0")
    return t, noise
