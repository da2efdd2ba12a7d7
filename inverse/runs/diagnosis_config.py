"""The diagnosis' configs (configs/diagnosis.json, configs/diagnosis-validation.json): their
schemas, read and checked once into a DiagnosisConfig before any run, and the regimes and
specimens they name."""
from inverse.runs import effects
from materials import params
from materials.errors import ConfigError
from materials.schema import check_fields, integer, list_of, nullable, number, obj, optional, safe_name, text, typed
from postprocess.experiments import load_record
from postprocess.features import FEATURES, TENSION_FEATURES, regime
from yade_scripts.cases import OVERRIDES, TENSION_BLOCK, read_base, read_config

SEED = integer(0, 2 ** 32 - 1)
COMMON_SCHEMA = {   # both diagnosis configs
    "name": safe_name, "specimen": text(), "loading": text(),
    "specimen_overrides": OVERRIDES, "loading_overrides": OVERRIDES,
    "seeds": list_of(SEED, 2, 50, distinct=True),
    "baseline_seeds": optional(list_of(SEED, 0, 50, distinct=True), []),
    "heldout_seeds": list_of(SEED, 1, 50, distinct=True),   # the reruns of a fitted effect: used by nothing else
    # the regime features compared: those the resolution study finds at full size on this specimen
    "features": list_of(text(tuple(FEATURES)), 1, len(FEATURES), distinct=True),
    # regimes compared on further specimens (the specimen above with these overrides on top), each
    # where the resolution study finds it at full size: one run of the diagnosis is a case on each.
    # A labelled one (another load, as the friction series' lateral stress) names its regimes
    # feature@label, so it may compare a feature the main specimen compares too. One with a
    # 'tension' block (width, height in mm) is a direct tension test of that block, with its own regimes
    "further_specimens": optional(list_of(obj({"specimen_overrides": OVERRIDES, "label": optional(safe_name, None),
                                               "tension": optional(TENSION_BLOCK, None),
                                               "features": list_of(text(tuple(FEATURES)), 1, len(FEATURES), distinct=True)}),
                                          0, 5), []),
    "sensitivity": obj({"magnitudes": list_of(number(0.0, 1.0, lo_open=True), 1, 10, distinct=True)}),
    "workers": integer(1, 64), "scheduler": optional(nullable(text())),
}
PAPER_SCHEMA = {**COMMON_SCHEMA, "records": list_of(text(), 1, 20, distinct=True),   # names or .json paths
                # a record's regimes that the reduced specimen does not reproduce, compared on this one
                "full_size": optional(nullable(obj({
                    "specimen_overrides": OVERRIDES, "seeds": list_of(SEED, 2, 50, distinct=True),
                    "baseline_seeds": optional(list_of(SEED, 0, 50, distinct=True), []),
                    # the effects simulated there for a record with a gap there (library names, or joined: a+b)
                    "effects": optional(list_of(text(), 0, 10, distinct=True), []),
                    "magnitudes": optional(list_of(number(0.0, 1.0, lo_open=True), 1, 10, distinct=True), [1.0]),
                    "heldout_seeds": optional(list_of(SEED, 0, 50, distinct=True), [])})), None)}
VALIDATION_SCHEMA = {**COMMON_SCHEMA, "material_set": text(),
                     "fractions": obj({"out_of_library": number(0.0, 1.0), "null": number(0.0, 1.0)}),
                     "noise_rel": list_of(number(0.0, 0.5, lo_open=True), 2, 2),
                     # the library effects drawn and simulated (names, or joined: a+b); absent: the whole library
                     "effects": optional(nullable(list_of(text(), 1, 10, distinct=True)), None)}
DiagnosisConfig = typed("DiagnosisConfig", {**PAPER_SCHEMA, **VALIDATION_SCHEMA})   # either kind; the other's fields None


def load_config(path, fields, overrides=None):
    """A diagnosis config (fields: PAPER_SCHEMA or VALIDATION_SCHEMA) checked whole, its records and
    material set too, before any run, as a DiagnosisConfig; `overrides` = (fields replacing the
    file's, where they come from)."""
    over, where = overrides or ({}, None)
    src = f"{path} with {where}" if over else str(path)
    cfg = DiagnosisConfig.of(check_fields({**read_config(path, src), **over}, fields, src))
    if set(cfg.baseline_seeds) & set(cfg.seeds):
        raise ConfigError(src, "baseline_seeds", "further seeds for the baseline only, none of 'seeds'", cfg.baseline_seeds)
    if set(cfg.heldout_seeds) & set(cfg.seeds + cfg.baseline_seeds):
        raise ConfigError(src, "heldout_seeds", "seeds neither 'seeds' nor 'baseline_seeds' use", cfg.heldout_seeds)
    if cfg.records is not None:
        for j, name in enumerate(cfg.records):
            try:
                load_record(name)
            except ConfigError as e:
                raise ConfigError(src, f"records[{j}]", f"a readable experiment record ({e})", name) from None
    if cfg.material_set is not None:
        params.named_set(cfg.material_set, src, "material_set")
    if cfg.fractions is not None and sum(cfg.fractions.values()) > 1.0:
        raise ConfigError(src, "fractions", "out_of_library + null <= 1", cfg.fractions)
    if cfg.noise_rel is not None and cfg.noise_rel[0] > cfg.noise_rel[1]:
        raise ConfigError(src, "noise_rel", "[low, high] with low <= high", cfg.noise_rel)
    base = read_base(cfg.as_dict(), src)
    seen = list(cfg.features)
    measured_by_its_test(cfg.features, None, src, "features")
    for j, more in enumerate(cfg.further_specimens):   # each named before any run
        field = f"further_specimens[{j}]"
        measured_by_its_test(more["features"], more.get("tension"), src, f"{field}.features")
        read_base({**cfg.as_dict(), "specimen_overrides": {**cfg.specimen_overrides, **more["specimen_overrides"]}}, f"{src} ({field})")
        named = regimes_of(more)
        if set(named) & set(seen):
            raise ConfigError(src, f"{field}.features", f"regimes no other specimen compares (already: {seen}; "
                              "a 'label' names a specimen's own)", more["features"])
        seen += named
    for j, name in enumerate(cfg.effects or []):
        effects.check_joined(name, src, f"effects[{j}]")
    if cfg.full_size:
        full_size_specimen(cfg, src)   # named before any run
        check_full_size_effects(cfg.full_size, src)
    return cfg, base


def measured_by_its_test(features, tension_block, src, field):
    """A specimen compares only features its test measures: a tension test's on a block, a shear test's otherwise."""
    own = set(TENSION_FEATURES) if tension_block else set(FEATURES) - set(TENSION_FEATURES)
    if set(features) - own:
        raise ConfigError(src, field, f"features of a {'tension' if tension_block else 'shear'} test ({sorted(own)})",
                          sorted(set(features) - own))


def regimes_of(more):
    """A further specimen's regime names: its features, as feature@label when it has a label."""
    return [regime(f, more.get("label")) for f in more["features"]]


def compared_features(cfg):
    """Every regime a diagnosis config compares: its specimen's, then each further specimen's."""
    return list(cfg.features) + [f for more in cfg.further_specimens for f in regimes_of(more)]


def full_size_specimen(cfg, src):
    """The specimen of the full-size check: the config's specimen with full_size's overrides."""
    return read_base({**cfg.as_dict(), "specimen_overrides": cfg.full_size["specimen_overrides"]}, f"{src} (full_size)")[0]


def check_full_size_effects(fs, src):
    """full_size's effects are the library's (or joined ones), and their runs have seeds of their own
    for the baseline and for the rerun of an attributed one."""
    for j, name in enumerate(fs["effects"]):
        effects.check_joined(name, src, f"full_size.effects[{j}]")
    if set(fs["baseline_seeds"]) & set(fs["seeds"]):
        raise ConfigError(src, "full_size.baseline_seeds", "further seeds for the baseline only, none of 'seeds'",
                          fs["baseline_seeds"])
    if fs["effects"] and (not fs["heldout_seeds"] or set(fs["heldout_seeds"]) & set(fs["seeds"] + fs["baseline_seeds"])):
        raise ConfigError(src, "full_size.heldout_seeds", "seeds for the rerun of an attributed effect that neither "
                          "'seeds' nor 'baseline_seeds' use (needed with 'effects')", fs["heldout_seeds"])
