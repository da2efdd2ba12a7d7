"""The determination's config (configs/determine.json): read and checked once, its two stages
resolved, and the key a shipped determination must still match."""
import hashlib
import json
import time

from inverse.numbers import determination as det
from materials import numerics, params
from materials.errors import ConfigError
from materials.schema import check_fields, integer, list_of, nullable, number, obj, optional, text, typed
from postprocess.experiments import load_record
from postprocess.results_io import git_commit, results_root
from yade_scripts.cases import MODEL_VERSION, OVERRIDES, TENSION_BLOCK, read_base, read_config

SEED = integer(0, 2 ** 32 - 1)
SCHEMA = {
    "name": text(), "specimen": text(), "loading": text(), "specimen_overrides": OVERRIDES, "loading_overrides": OVERRIDES,
    "seeds": list_of(SEED, 4, 20, distinct=True),               # every target is a mean over these
    "lateral_stress": list_of(number(0.0, 20.0, lo_open=True), 1, 5, distinct=True),   # the friction series besides 0
    "tension": TENSION_BLOCK,
    "log_step": number(0.01, 1.0),                              # one-at-a-time step of log k for the Jacobian
    "bounds": list_of(number(0.01, 100.0), 2, 2),               # of every factor
    "tolerance": obj({"peak_tau": number(0.0, 1.0, lo_open=True), "mu": number(0.0, 1.0, lo_open=True),
                      "ft": number(0.0, 1.0, lo_open=True)}),   # relative (mu: absolute)
    "max_log_step": number(0.01, 2.0),                          # largest change of log k per check
    "max_iterations": integer(1, 10), "workers": integer(1, 64), "scheduler": optional(nullable(text())),
    # where the search makes its Jacobian: factors on the record's set (1 each when absent)
    "start_factors": optional(nullable(obj({p: number(0.01, 100.0) for p in det.PARAMETERS})), None),
    # checks on a finer specimen from the coarse one's answer: the determined set holds at that resolution
    "refine": optional(nullable(obj({"specimen_overrides": OVERRIDES, "loading_overrides": OVERRIDES,
                                     "max_iterations": integer(1, 10),
                                     "seeds": optional(list_of(SEED, 4, 20, distinct=True), None),
                                     # a check runs these first of its seeds; too small a chance to meet there skips the rest
                                     "screen_seeds": optional(nullable(integer(2, 19)), None),
                                     # ... and the rest only when the first give it at least this chance to meet
                                     "screen_chance": optional(nullable(number(0.0, 1.0, lo_open=True, hi_open=True)), None),
                                     # the finer specimen's value over the coarse one's at one set: aims the first check
                                     "resolution_ratio": optional(nullable(obj({q: number(0.1, 10.0) for q in det.QUANTITIES})),
                                                                  None)})), None),
}


# A stage of the search (the coarse one or refine's) also carries refine's screening and aim; a
# config file sets them only inside refine
STAGE_FIELDS = ("screen_seeds", "screen_chance", "resolution_ratio")
DeterminationConfig = typed("DeterminationConfig", {**SCHEMA, **{f: None for f in STAGE_FIELDS}})


def runs_root():
    """<record>/ and predict-<record>/: the simulations, reused by config hash."""
    return results_root() / "determine-runs"


def load_config(path):
    """The config as a DeterminationConfig, and its (specimen, loading), checked before any run."""
    src = str(path)
    cfg = DeterminationConfig.of(check_fields(read_config(path, src), SCHEMA, src))
    if not cfg.bounds[0] < 1.0 < cfg.bounds[1]:
        raise ConfigError(src, "bounds", "[low, high] with low < 1 < high (factors on the record's set)", cfg.bounds)
    lo, hi = cfg.bounds
    for p, k in (cfg.start_factors or {}).items():
        if not lo <= k <= hi:
            raise ConfigError(src, f"start_factors.{p}", f"within the bounds [{lo}, {hi}]", k)
    base = read_base(cfg.as_dict(), src)
    stage, _ = final_stage(cfg, base, src)   # a bad refine specimen or loading is named before any run
    if stage.screen_seeds and stage.screen_seeds >= len(stage.seeds):
        raise ConfigError(src, "refine.screen_seeds", f"fewer than the refine stage's {len(stage.seeds)} seeds",
                          stage.screen_seeds)
    if stage.screen_seeds and stage.screen_chance is None:
        raise ConfigError(src, "refine.screen_chance", "present with screen_seeds: a number in (0, 1), the least chance "
                          "of meeting every target for which a screened check runs its other seeds")
    return cfg, base


def final_stage(cfg, base, src):
    """The config and (specimen, loading) of the determination's last stage, the one the determined
    set is meant for: the refine stage's (its seeds, checks, specimen and loading), or the search's own."""
    ref = cfg.refine
    if not ref:
        return cfg, base
    over = {"specimen_overrides": {**cfg.specimen_overrides, **ref["specimen_overrides"]},
            "loading_overrides": {**cfg.loading_overrides, **ref["loading_overrides"]}}
    return (cfg.replace(seeds=ref.get("seeds") or cfg.seeds, max_iterations=ref["max_iterations"],
                        **{f: ref.get(f) for f in STAGE_FIELDS}),
            read_base({**cfg.as_dict(), **over}, f"{src} (refine)"))


def determination_key(record, loaded, src="configs/determine.json"):
    """A hash of what a determination's answer rests on besides the code: its config (without the
    cluster's size) with both stages' specimen and loading resolved, the law's numerics, the record
    and the set it starts from. loaded: load_config's (cfg, base). A shipped determination whose
    key differs is stale."""
    cfg, base = loaded
    _, final = final_stage(cfg, base, src)
    rec = load_record(record)
    body = {"config": {k: v for k, v in cfg.as_dict().items() if k not in ("workers", "scheduler")}, "search": base,
            "final": final, "numerics": numerics.load(), "record": {k: v for k, v in rec.items() if k != "path"},
            "base_set": params.material_set(rec["material_set"]).to_dict()}
    return hashlib.sha256(json.dumps(body, sort_keys=True).encode()).hexdigest()[:12]


def provenance(record, loaded, cfg_path):
    """What a shipped determination must still match: the model version and the config's key."""
    return {"model_version": MODEL_VERSION, "config_key": determination_key(record, loaded, cfg_path),
            "config": str(cfg_path), "commit": git_commit(), "date": time.strftime("%Y-%m-%d")}
