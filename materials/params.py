"""Material parameter sets (the paper's four), link parameters for the disk assembly, validation.

A MaterialSet is in the paper's units (N/mm2); LinkParams are SI (N, m) for YADE.
"""
import math
from dataclasses import dataclass, asdict
from pathlib import Path

from materials import lattice, schema, strength
from materials.errors import ConfigError, require_number

HERE = Path(__file__).resolve().parent
PAPER_FILE = HERE / "paper.json"
ASSUMED_FILE = HERE / "assumed.json"
CALIBRATION_FILE = HERE / "calibration_factors.json"
ROOT_CONFIGS = HERE.parent / "configs"
MPA = 1.0e6  # Pa per N/mm2
WC_VALUES = ("0.6", "0.9")
SET_KINDS = ("test", "eq")


def _fact(value_check, note="source"):
    """One stated value: the value, its unit and where it comes from (or why it is assumed)."""
    return schema.obj({"value": value_check, "unit": schema.optional(schema.text()), note: schema.text()})


_POSITIVE = schema.number(0.0, lo_open=True)
ASSUMED_SCHEMA = {
    "concrete_density": _fact(schema.number(500.0, 5000.0), "why"),
    "steel": schema.obj({"E": _fact(_POSITIVE, "why"), "yield_strength": _fact(_POSITIVE, "why"),
                         "ultimate_strain": _fact(schema.number(0.0, 1.0, lo_open=True), "why"),
                         "bar_diameter": _fact(schema.number(0.0, 40.0, lo_open=True), "why")}),
}


def paper_facts():
    return schema.once_per_content(_checked_paper_facts, PAPER_FILE)


def assumed_facts():
    return schema.once_per_content(_checked_assumed_facts, ASSUMED_FILE, depends_on=(PAPER_FILE,))


def _checked_paper_facts(path):
    d = schema.load(path, PAPER_SCHEMA)
    if set(d["concrete"]) != set(WC_VALUES):
        raise ConfigError(path, "concrete", f"one entry per w/c of the paper {list(WC_VALUES)}", sorted(d["concrete"]))
    return d


def _checked_assumed_facts(path):
    d = schema.load(path, ASSUMED_SCHEMA)
    fy, fu = d["steel"]["yield_strength"]["value"], paper_facts()["reinforcement"]["ultimate_strength"]["value"]
    if fy > fu:   # the bar yields before it breaks
        raise ConfigError(path, "steel.yield_strength.value", f"at most the paper's ultimate strength {fu} N/mm2", fy)
    return d


@dataclass(frozen=True)
class MaterialSet:
    """One parameter set of Table 2: stresses in N/mm2, E in N/mm2, density in kg/m3."""
    name: str
    wc: str
    fc: float
    E: float
    nu: float
    cohesion: float
    friction: float
    ft: float
    tensile_strain: float
    density: float
    fracture_energy: float = 0.0        # N/mm; 0 = Table 1's brittle cut-off (materials/mechanisms.py)
    precracked_fraction: float = 0.0    # shrinkage pre-cracks; 0 = none
    aggregates: dict = None             # meso-structure; None = a homogeneous concrete
    dashpot_ratio: float = 0.0          # the links' Voigt-Kelvin dashpots, a damping ratio; 0 = none

    # the material file's schema (units as above); a name becomes a folder name, so it is restricted
    SCHEMA = {
        "name": schema.safe_name,
        "wc": schema.text(),                               # water/cement ratio, e.g. "0.6"
        "fc": schema.number(0.0, strength.FC_MAX, lo_open=True),     # compressive strength N/mm2
        "E": schema.number(1e3, 1e6),                      # Young's modulus N/mm2
        "nu": schema.number(lattice.NU_MIN, lattice.NU_MAX, lo_open=True),   # Poisson's ratio the lattice can represent
        "cohesion": schema.number(0.0, 100.0, lo_open=True),   # N/mm2
        "friction": schema.number(0.0, 5.0),               # friction coefficient
        "ft": schema.number(0.0, 50.0, lo_open=True),      # tensile strength N/mm2
        "tensile_strain": schema.number(0.0, 0.1, lo_open=True),   # ultimate tensile strain (-)
        "density": schema.number(100.0, 10000.0),          # kg/m3
        # the mechanisms concrete adds to Table 1 (materials/mechanisms.py), each off at its default
        "fracture_energy": schema.optional(schema.number(0.0, 1.0)),          # N/mm (= 1000 J/m2)
        "precracked_fraction": schema.optional(schema.number(0.0, 0.5)),
        "aggregates": schema.optional(schema.nullable(schema.obj({
            "volume_fraction": schema.number(0.0, 0.6, lo_open=True),          # of the specimen's area
            "diameter": schema.list_of(schema.number(1.0, 100.0), 2, 2),       # mm, [smallest, largest]
            "stiffness_ratio": schema.number(1.0, 10.0),                       # aggregate kn, ks / mortar's
            "strength_ratio": schema.number(0.2, 10.0),                        # aggregate T, C / mortar's
            "itz_factor": schema.number(0.05, 1.0)}))),                        # ITZ T, C / mortar's
        # of each link's two-disk mode (yade_scripts/model/dashpots.py); 1 = critical
        "dashpot_ratio": schema.optional(schema.number(0.0, 1.0)),
    }
    DEFAULTS = {"fracture_energy": 0.0, "precracked_fraction": 0.0, "aggregates": None, "dashpot_ratio": 0.0}   # mechanisms off

    @classmethod
    def from_dict(cls, data, source):
        d = schema.check_fields(data, cls.SCHEMA, str(source))
        agg = d.get("aggregates")
        if agg and agg["diameter"][0] > agg["diameter"][1]:
            raise ConfigError(source, "aggregates.diameter", "[smallest, largest] with smallest <= largest", agg["diameter"])
        return cls(**d)

    @classmethod
    def within(cls, data, source):
        """The set among a larger record's fields (a determination's material_set carries its factors too)."""
        return cls.from_dict({k: v for k, v in data.items() if k in cls.SCHEMA}, source)

    def to_dict(self):
        """The set as a file would hold it; a mechanism at its default (off) is left out, so a
        case without mechanisms keeps its name (hash) from before they existed."""
        return {k: v for k, v in asdict(self).items() if k not in self.DEFAULTS or v != self.DEFAULTS[k]}

    @property
    def mechanisms(self):
        """Names of the mechanisms this set switches on."""
        return [k for k in self.DEFAULTS if getattr(self, k) != self.DEFAULTS[k]]


_SET = MaterialSet.SCHEMA   # the paper's values become set fields: the same ranges (E and the strain in Table 2's units)
PAPER_SCHEMA = {
    "concrete": schema.map_of(schema.text(WC_VALUES), schema.obj({
        "fc": _fact(_SET["fc"]), "E": _fact(schema.number(0.1, 100.0)), "nu": _fact(_SET["nu"]),
        "cohesion_test": _fact(_SET["cohesion"]), "cohesion_eq": _fact(_SET["cohesion"]), "friction": _fact(_SET["friction"]),
        "ft_test": _fact(_SET["ft"]), "ft_eq": _fact(_SET["ft"]), "tensile_strain": _fact(schema.number(0.0, 1e5, lo_open=True)),
        "shear_strength_test": _fact(_SET["cohesion"])})),
    "reinforcement": schema.obj({"ultimate_strength": _fact(_POSITIVE)}),
    "eccentricity": _fact(schema.number(0.0)), "crack_sequence": _fact(schema.text()),
}


def paper_set(wc, kind):
    """Table 2 parameter set: kind 'test' (measured) or 'eq' (ft and C from Eqs. 1 and 4)."""
    if wc not in WC_VALUES or kind not in SET_KINDS:
        raise ConfigError("material set", "name", f"a paper set 'wc<w/c>-<kind>' with w/c in {WC_VALUES} and "
                          f"kind in {SET_KINDS}, or a path to a .json material file", f"wc{wc}-{kind}")
    c = paper_facts()["concrete"][wc]
    fc = c["fc"]["value"]
    if kind == "test":
        ft, coh = c["ft_test"]["value"], c["cohesion_test"]["value"]
    else:
        ft = strength.ft_direct_tension(fc)
        coh = strength.cohesion(ft, fc)
    return MaterialSet(name=f"wc{wc}-{kind}", wc=wc, fc=fc, E=c["E"]["value"] * 1e4, nu=c["nu"]["value"],
                       cohesion=coh, friction=c["friction"]["value"], ft=ft,
                       tensile_strain=c["tensile_strain"]["value"] * 1e-6,
                       density=assumed_facts()["concrete_density"]["value"])


def material_set(spec):
    """A set by name ('wc0.6-test', 'wc0.9-eq', ...) or from a JSON file path."""
    if isinstance(spec, str) and spec.startswith("wc") and "-" in spec and not spec.endswith(".json"):
        wc, kind = spec[2:].split("-", 1)
        return paper_set(wc, kind)
    if not isinstance(spec, str) or not spec.endswith(".json"):
        raise ConfigError("material set", "name", "a paper set 'wc<0.6|0.9>-<test|eq>' or a path to a .json material file", spec)
    m = MaterialSet.from_dict(schema.read_json(spec), spec)
    paper = {s.name: s for s in all_paper_sets()}
    if m.name in paper and m != paper[m.name]:   # its cases would pass for the paper set's
        raise ConfigError(spec, "name", f"a name no paper set has ({', '.join(paper)} are the paper's)", m.name)
    return m


def named_set(spec, source, field):
    """The material set a file names in one of its fields, an error naming that file and field if it cannot be read."""
    try:
        return material_set(spec)
    except ConfigError as e:
        raise ConfigError(source, field, f"a usable material set ({e})", spec) from None


def all_paper_sets():
    return [paper_set(wc, k) for wc in WC_VALUES for k in SET_KINDS]


def assembly_name(disorder):
    """The calibration entry of a packing: 'hex' (the regular lattice) or 'disordered-<d>'."""
    return "hex" if disorder == 0 else f"disordered-{disorder:g}"


def assembly_disorder(name):
    """The inverse of assembly_name: 'hex' -> 0, 'disordered-0.1' -> 0.1."""
    prefix, _, d = str(name).partition("-")
    try:
        v = 0.0 if name == "hex" else float(d)
    except ValueError:
        v = -1.0
    if not (name == "hex" or (prefix == "disordered" and 0.0 < v <= 0.25)):
        raise ConfigError("assembly", "name", "'hex' or 'disordered-<d>' with 0 < d <= 0.25", name)
    return v


CALIBRATION_SCHEMA = {"assemblies": schema.map_of(schema.safe_name, schema.obj({   # factors far from 1: not a correction
    "kn_factor": schema.number(0.2, 5.0), "ks_factor": schema.number(0.2, 5.0), "source": schema.text()}))}


def calibration_factors(assembly):
    """Stiffness correction factors for an assembly type (1.0 = closed form exact)."""
    data = schema.load(CALIBRATION_FILE, CALIBRATION_SCHEMA)
    if assembly not in data["assemblies"]:
        raise ConfigError(CALIBRATION_FILE, "assemblies", f"an entry for '{assembly}' "
                          f"(known: {sorted(data['assemblies'])})")
    a = data["assemblies"][assembly]
    return a["kn_factor"], a["ks_factor"]


@dataclass(frozen=True)
class LinkParams:
    """Per-link parameters for equal disks of radius R in a lattice of thickness t (SI units)."""
    kn: float        # N/m
    ks: float        # N/m
    area: float      # m2, link width (2R/sqrt 3) x t
    T: float         # N, tension cut-off force ft * area
    C: float         # N, cohesion force c * area
    mu: float        # friction coefficient
    L0: float        # m, initial centre distance of touching disks
    L_ut: float      # m, separation length: L0 (1 + tensile_strain)
    disk_mass: float     # kg, disk of thickness t
    disk_inertia: float  # kg m2, 0.5 m R2

    def validate(self, source="link parameters"):
        for f in ("kn", "area", "L0", "disk_mass", "disk_inertia"):
            require_number(source, f, getattr(self, f), 0.0, None, lo_open=True)
        for f in ("ks", "T", "C", "mu"):
            require_number(source, f, getattr(self, f), 0.0, None)
        require_number(source, "L_ut", self.L_ut, self.L0, None, lo_open=True)
        cutoff = self.L0 + self.T / self.kn
        if self.L_ut <= cutoff:
            raise ConfigError(source, "L_ut", f"beyond the opening at tension cut-off, L0 + T/kn = {cutoff:.6g} m",
                              self.L_ut)
        return self


def link_params(mat: MaterialSet, radius, thickness, assembly="hex", factors=None):
    """Map a MaterialSet to the link parameters of the chosen assembly (Section 3 and Table 2).

    factors (kn, ks) override the stored calibration (used only while fitting it)."""
    require_number("specimen", "radius", radius, 0.0, None, lo_open=True)
    require_number("specimen", "thickness", thickness, 0.0, None, lo_open=True)
    fkn, fks = factors or calibration_factors(assembly)
    kn, ks = lattice.link_stiffness(mat.E * MPA, mat.nu, thickness)
    area = lattice.link_area(radius, radius, thickness)
    L0 = 2.0 * radius
    mass = mat.density * math.pi * radius ** 2 * thickness
    return LinkParams(kn=kn * fkn, ks=ks * fks, area=area, T=mat.ft * MPA * area, C=mat.cohesion * MPA * area,
                      mu=mat.friction, L0=L0, L_ut=L0 * (1.0 + mat.tensile_strain), disk_mass=mass,
                      disk_inertia=0.5 * mass * radius ** 2).validate(f"material set {mat.name}")
