"""Experiment records (materials/experiments/*.json, format in its README): read, resolve, validate."""
import json
from pathlib import Path

import numpy as np
import pandas as pd

from materials import params
from materials.errors import ConfigError, require_fields, require_number
from postprocess.features import FEATURES, initial_stiffness

ROOT = Path(__file__).resolve().parent.parent
RECORDS = ROOT / "materials" / "experiments"
RECORD_FIELDS = ("name", "specimen", "material_set", "sigma_n", "measured", "curves")
MATERIAL_QUANTITIES = ("fc", "E", "nu", "friction", "ft")


def _paper_value(ref, source, field):
    node = params.paper_facts()
    for part in ref.split("/"):
        if not isinstance(node, dict) or part not in node:
            raise ConfigError(source, field, f"a path into materials/paper.json (no '{part}' in '{ref}')", ref)
        node = node[part]
    return node.get("value") if isinstance(node, dict) else node


def load_record(path):
    """-> dict(name, material_set, sigma_n, values {q: value}, noise {q: sd}, how {q: text})."""
    path = Path(path)
    if not path.is_absolute() and not path.exists():
        path = RECORDS / path if (RECORDS / path).exists() else RECORDS / f"{path}.json"
    src = str(path)
    try:
        d = json.loads(path.read_text())
    except (OSError, json.JSONDecodeError) as e:
        raise ConfigError(src, "<file>", f"a readable JSON experiment record ({e})") from None
    require_fields(src, d, RECORD_FIELDS)
    if not isinstance(d["name"], str) or not d["name"].replace("-", "").replace(".", "").isalnum():
        raise ConfigError(src, "name", "a plain name (letters, digits, '-', '.')", d["name"])
    params.material_set(d["material_set"])   # raises if unknown
    require_number(src, "sigma_n", d["sigma_n"], 0.0, 20.0)
    values, noise, how = {}, {}, {}
    if not isinstance(d["measured"], dict):
        raise ConfigError(src, "measured", "an object of quantity -> {value or ref, unit, how, noise}")
    for q, m in d["measured"].items():
        field = f"measured.{q}"
        if q not in FEATURES and q not in MATERIAL_QUANTITIES:
            raise ConfigError(src, field, f"one of {sorted(FEATURES) + list(MATERIAL_QUANTITIES)}", q)
        if not isinstance(m, dict) or ("value" not in m and "ref" not in m):
            raise ConfigError(src, field, "an object with 'value' or 'ref'")
        v = m["value"] if "value" in m else _paper_value(m["ref"], src, field + ".ref")
        values[q] = require_number(src, field + ".value", v)
        if "noise" in m:
            noise[q] = require_number(src, field + ".noise", m["noise"], 0.0)
        elif "noise_rel" in m:
            noise[q] = require_number(src, field + ".noise_rel", m["noise_rel"], 0.0, 1.0) * abs(values[q])
        else:
            noise[q] = 0.0
        how[q] = m.get("how", "")
    if not isinstance(d["curves"], list):
        raise ConfigError(src, "curves", "a list of {file, x, y, how}")
    for j, c in enumerate(d["curves"]):
        field = f"curves[{j}]"
        require_fields(f"{src} ({field})", c, ("file", "x", "y"))
        csv = path.parent / c["file"]
        try:
            df = pd.read_csv(csv)
        except (OSError, pd.errors.ParserError) as e:
            raise ConfigError(src, field + ".file", f"a readable CSV beside the record ({e})", c["file"]) from None
        for col in (c["x"], c["y"]):
            if col not in df.columns:
                raise ConfigError(str(csv), col, f"a column of the curve (columns: {list(df.columns)})")
        if (c["x"], c["y"]) == ("gamma", "tau"):   # a shear curve gives three regimes
            tau, gam = df["tau"].to_numpy(float), df["gamma"].to_numpy(float)
            ip = int(np.argmax(tau))
            values.setdefault("peak_tau", float(tau[ip]))
            values.setdefault("gamma_peak", float(gam[ip]) * 1e6)
            values.setdefault("initial_stiffness", initial_stiffness(pd.DataFrame({"tau": tau * 1e6, "gamma": gam})))
            for q in ("peak_tau", "gamma_peak", "initial_stiffness"):
                noise.setdefault(q, 0.0)
    return {"name": d["name"], "material_set": d["material_set"], "sigma_n": float(d["sigma_n"]),
            "specimen": d["specimen"], "values": values, "noise": noise, "how": how, "path": src}


def paper_records():
    return [load_record(p) for p in sorted(RECORDS.glob("paper-*.json"))]
