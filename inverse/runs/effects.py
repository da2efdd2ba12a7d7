"""The effect library (materials/effects.json): apply a named effect with a magnitude to a case.

Pure Python: a case dict in, a new case dict out. Magnitude u in [0, 1] moves the target field
from its baseline value (the effect's 'baseline' where the case lacks the field) to the effect's
alternative (or baseline x factor), linearly or, with "scale": "log", geometrically. u = 0 is the
case unchanged; "shift" adds to the baseline instead (a confinement adds to whatever lateral
stress a test has). A target may be nested (material.aggregates.volume_fraction); 'with' supplies
the parent object's other fields when the case lacks it. 'realized_as' names the measure by which a
specimen realizes a field only on its lattice (realized_magnitude)."""
import copy
import functools
import json

import numpy as np

from inverse.numbers.joined import JOINED, components
from materials import numerics, params, schema
from materials.errors import ConfigError, require_number
from materials.schema import map_of, number, obj, optional, safe_name, text
from yade_scripts.cases import DEFAULT_BASE, ROOT, check_case, read_base
from yade_scripts.specimen import SpecimenGeometry, load_specimen

LIBRARY = ROOT / "materials" / "effects.json"
SECTIONS = ("specimen", "loading", "material")
SCALES = ("linear", "log", "switch")   # switch: the alternative for any u > 0 (a packing needs its calibration)
# realized_magnitude's measures of a specimen's geometry, in m
REALIZED = {"plate_offset": lambda g: 0.5 * (g.support_x - g.load_x)}   # the plates' centres' mean distance from the shear plane


def names(lib, group):
    """The effect names of one group ('effects' or 'out_of_library')."""
    return list(lib[group])


EFFECT_SCHEMA = {"target": text(), "alternative": optional(number()), "factor": optional(number(0.0, lo_open=True)),
                 "shift": optional(number()),
                 "baseline": optional(number()), "with": optional(map_of(safe_name, map_of(text(), schema.anything))),
                 "scale": optional(text(SCALES), "linear"), "realized_as": optional(text(tuple(REALIZED))),
                 "needs": optional(text()), "unit": text(), "mechanism": text()}
GROUPS = ("effects", "out_of_library", "model_checks")
LIBRARY_SCHEMA = {"effects": map_of(safe_name, obj(EFFECT_SCHEMA)), "out_of_library": map_of(safe_name, obj(EFFECT_SCHEMA)),
                  "model_checks": optional(map_of(safe_name, obj(EFFECT_SCHEMA)), {})}


def library(path=LIBRARY):
    """The effect library, checked whole (each effect at full magnitude too); read again when the file changes."""
    return schema.once_per_content(_checked_library, str(path))


def _checked_library(src):
    d = schema.load(src, LIBRARY_SCHEMA)
    for group in GROUPS:
        for name, e in d[group].items():
            for key in (k for k in ("target", "needs") if k in e):   # both name a field of a case
                sec, _, field = e[key].partition(".")
                if sec not in SECTIONS or not field:
                    raise ConfigError(src, f"{group}.{name}.{key}", f"'<{'|'.join(SECTIONS)}>.<field>'", e[key])
            sec = e["target"].partition(".")[0]
            if sum(k in e for k in ("alternative", "factor", "shift")) != 1:
                raise ConfigError(src, f"{group}.{name}", "exactly one of 'alternative', 'factor' or 'shift'")
            if e.get("realized_as") and sec != "specimen":
                raise ConfigError(src, f"{group}.{name}.realized_as", "a specimen field's effect", e["realized_as"])
            if "shift" in e and e["scale"] != "linear":
                raise ConfigError(src, f"{group}.{name}.scale", "'linear' for a shift", e["scale"])
            for end in ("alternative", "baseline"):
                if e["scale"] == "log" and e.get(end, 1.0) <= 0:
                    raise ConfigError(src, f"{group}.{name}.{end}", "a positive value on a log scale", e[end])
            parents = e["target"].split(".")[1:-1]
            for k in e.get("with", {}):   # 'with' fills a nested target's parents; any other key would be unused
                if k not in parents:
                    raise ConfigError(src, f"{group}.{name}.with.{k}", f"a parent of the target ({parents or 'none'})")
    check_at_full_magnitude(d, src)
    return d


def check_at_full_magnitude(lib, src):
    """Each effect at magnitude 1 on the default case passes every check a case gets before it runs,
    so a value out of range is named here, in the library, and not first in a case of a long run.
    (At u = 0 the case is unchanged, and a range holds between its two ends.)"""
    spec, loading = read_base(DEFAULT_BASE, src)
    ref = {"case_id": "effect-check", "specimen": spec, "loading": loading,
           "material": params.paper_set("0.6", "test").to_dict(), "numerics": numerics.load()}
    for group in GROUPS:
        for name in lib[group]:
            try:
                check_case(apply(ref, name, 1.0, lib), f"{name} at magnitude 1")
            except ConfigError as err:
                raise ConfigError(src, f"{group}.{name}", f"an effect whose full magnitude gives a case that can run ({err})") from None


def effect_spec(name, lib=None):
    lib = lib or library()
    for group in GROUPS:
        if name in names(lib, group):
            return lib[group][name]
    known = [n for g in GROUPS for n in names(lib, g)]
    raise ConfigError(str(LIBRARY), "effect", f"one of {known}", name)


def _plane_strain(material, u):
    nu = material["nu"]
    m = dict(material)
    m["E"] = material["E"] * (1 + u * (1 / (1 - nu ** 2) - 1))
    m["nu"] = nu * (1 + u * (1 / (1 - nu) - 1))
    return m


def target_value(e, baseline, u):
    end = e["alternative"] if "alternative" in e else baseline + e["shift"] if "shift" in e else baseline * e["factor"]
    if e.get("scale") == "switch":
        return end if u > 0 else baseline
    if e.get("scale", "linear") == "log":   # equal steps in u are equal ratios: u = 0.5 of a 10x rate is 3.16x
        if baseline <= 0:
            raise ConfigError(str(LIBRARY), e["target"], "a positive value in the case for an effect on a log scale", baseline)
        return baseline * (end / baseline) ** u
    return baseline + u * (end - baseline)


def check_joined(name, src, field, lib=None):
    """A name of the library's effects, or of two or more of them joined by '+', none realized on
    the lattice (their staircases would not combine into one)."""
    lib = lib or library()
    parts = components(name)
    known = names(lib, "effects")
    bad = [p for p in parts if p not in known or (len(parts) > 1 and lib["effects"][p].get("realized_as"))]
    if bad or len(set(parts)) < len(parts):
        raise ConfigError(src, field, f"a library effect ({known}) or distinct ones joined by '{JOINED}', none with "
                          "'realized_as'", name)
    return name


def apply(case, name, u, lib=None):
    """A copy of case with effect `name` at magnitude u (0 = baseline); a joined name applies each
    of its components at u."""
    if JOINED in name:
        for part in components(name):
            case = apply(case, part, u, lib)
        return case
    require_number("effect magnitude", name, u, 0.0, 1.0)
    e = effect_spec(name, lib)
    c = copy.deepcopy(case)
    if "needs" in e:   # an effect on something the case does not have would change nothing, and say it did
        sec, _, field = e["needs"].partition(".")
        if not case.get(sec, {}).get(field):
            raise ConfigError(f"{case.get('case_id', 'case')}: {e['needs']}", name,
                              f"a case whose {e['needs']} is present and not empty (the effect acts through it)",
                              case.get(sec, {}).get(field))
    if u == 0:
        return c
    path = e["target"].split(".")
    if e["target"] == "material.plane_strain":
        c["material"] = _plane_strain(c["material"], u)
    else:
        parent = c[path[0]]
        for key in path[1:-1]:   # a nested target: its parent object, from 'with' if the case has none
            if parent.get(key) is None:
                parent[key] = copy.deepcopy(e.get("with", {}).get(key, {}))
            parent = parent[key]
        base = parent.get(path[-1])
        if base is None:
            if "baseline" not in e:
                raise ConfigError(str(LIBRARY), f"{name}.baseline", f"the value an absent {e['target']} stands for")
            base = e["baseline"]
        parent[path[-1]] = target_value(e, base, u)
    if e["target"] == "loading.plate_velocity":   # the same plate travel at the new speed
        c["loading"]["max_steps"] = int(case["loading"]["max_steps"] * case["loading"]["plate_velocity"]
                                        / c["loading"]["plate_velocity"]) + 1
    return c


class Realized:
    """What a specimen makes of an effect's magnitude, a staircase: at(u), the share of the effect's
    full change of the realized measure at u (levels[i] from steps[i - 1] on), and knots, the last u
    before each step and the step, so that anything read piecewise linearly between knots follows it.
    Identity (no steps) for an effect without 'realized_as'."""

    def __init__(self, steps=(), levels=None):
        self.steps, self._levels = tuple(steps), None if levels is None else np.asarray(levels, float)
        self.knots = tuple(v for s in self.steps for v in (s - STEP_WIDTH, s))

    def at(self, u):
        if self._levels is None:
            return np.asarray(u, float) if np.ndim(u) else float(u)
        v = self._levels[np.searchsorted(self.steps, u, side="right")]
        return v if np.ndim(u) else float(v)


STEP_WIDTH = 1e-6   # a step is read as a ramp this wide in u
AS_GIVEN = Realized()


def realized_magnitude(name, spec, lib=None):
    """Effect `name` on the specimen `spec` (a specimen config dict) as the specimen realizes it.

    A plate bears on whole disks: moving its edge (eccentricity) changes which disks it holds only
    where the edge passes a disk centre, so on 5 mm disks u 0.875 and 1 give one geometry and u 0.77
    that of u 0.75. The measure ('realized_as') is read from the geometry, over its change from u 0
    to 1, at every step: a staircase in u."""
    if JOINED in name:   # its components are read as given (check_joined)
        return AS_GIVEN
    e = effect_spec(name, lib)
    if not e.get("realized_as"):
        return AS_GIVEN
    return _lattice_realized(name, e["realized_as"], json.dumps(spec, sort_keys=True))


@functools.lru_cache(maxsize=None)
def _lattice_realized(name, measure, spec_json):
    spec, of_geometry = json.loads(spec_json), REALIZED[measure]

    @functools.lru_cache(maxsize=None)
    def value(u):
        c = apply({"specimen": spec}, name, u)["specimen"]
        g = SpecimenGeometry(load_specimen(c, f"{name} at {u:g}"))
        return round(of_geometry(g), 9)   # to the nm: the same disks give the same value

    lo, hi = value(0.0), value(1.0)
    if hi == lo:   # the lattice realizes none of the change: read as given
        return AS_GIVEN
    grid = np.linspace(0.0, 1.0, 401)   # a cell of 0.0025 in u may hold more than one step: each is found
    steps, levels = [], [lo]
    for a, b in zip(grid[:-1].tolist(), grid[1:].tolist()):
        while levels[-1] != value(b):   # bisect to the first u past the next step in (a, b]
            u_in, u_out = a, b
            while u_out - u_in > 1e-9:
                m = 0.5 * (u_in + u_out)
                u_in, u_out = (m, u_out) if value(m) == levels[-1] else (u_in, m)
            steps.append(u_out)
            levels.append(value(u_out))
            a = u_out
    return Realized(steps, (np.array(levels) - lo) / (hi - lo))
