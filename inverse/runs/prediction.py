"""The blind prediction of a record from another's determination (through Eqs. 1 and 4 and its own
f'c, E and nu), and the shipping of determinations and predictions into materials/determined/."""
import json
import shutil
import time

from inverse.numbers import determination as det
from inverse.runs.determination_config import determination_key, final_stage, load_config, provenance, runs_root
from inverse.runs.simulated_tests import Tests
from materials import params, strength
from materials.errors import ConfigError
from materials.schema import SAFE_NAME
from postprocess.experiments import load_record, targets_of
from postprocess.results_io import SHIPPED, determination_summary, move_aside, results_root, write_json
from yade_scripts.cases import MODEL_VERSION


def eq_mapping(summary):
    """What FROM's determination learnt, as factors on the Eq. values of its own f'c."""
    s, base = summary["material_set"], summary["base_set"]
    ft_eq = strength.ft_direct_tension(base["fc"])
    return {"cohesion": s["cohesion"] / strength.cohesion(ft_eq, base["fc"]), "ft": s["ft"] / ft_eq,
            "friction": s["friction"]}


def predict(src, dst, cfg_path="configs/determine.json"):
    t0 = time.time()
    loaded = load_config(cfg_path)   # read once: the key of the provenance is made from it too
    cfg, (spec, loading) = loaded
    try:
        rec = load_record(dst)
    except ConfigError as e:
        raise ConfigError("make predict", "TO", f"a readable record ({e})", dst) from None
    if not isinstance(src, str) or not SAFE_NAME.match(src):   # FROM names a folder of results/determine/
        raise ConfigError("make predict", "FROM", "the name of a determined record", src)
    if src == rec["name"]:
        raise ConfigError("make predict", "TO", "another record than FROM (a record predicted from its own determination is not blind)", dst)
    p, from_summary = determination_summary("determine", src)
    if p is None:
        raise ConfigError("make predict", "FROM", f"a determined record (run: make determine RECORD={src})", src)
    learnt = eq_mapping(from_summary)
    measured, _ = targets_of(rec)
    to_base = params.material_set(rec["material_set"]).to_dict()
    fc = rec["values"].get("fc", to_base["fc"])
    ft_eq = strength.ft_direct_tension(fc)
    mat = {**to_base, "name": f"pred-{src}-to-{rec['name']}", "fc": fc,
           "E": rec["values"]["E"] * 1e4 if "E" in rec["values"] else to_base["E"],   # records give E in 1e4 N/mm2 (Table 2)
           "nu": rec["values"].get("nu", to_base["nu"]),
           "cohesion": learnt["cohesion"] * strength.cohesion(ft_eq, fc), "ft": learnt["ft"] * ft_eq,
           "friction": learnt["friction"]}
    stage_cfg, (spec, stage_loading) = final_stage(cfg, (spec, loading), cfg_path)
    tests = Tests(stage_cfg, spec, stage_loading, runs_root() / f"predict-{rec['name']}")
    (m,) = tests.run([mat], f"predict {src} -> {rec['name']}")
    sim = det.summary(m)
    out = results_root() / "predict" / f"{src}-to-{rec['name']}"
    move_aside(out)   # a finished prediction is kept, never overwritten
    summary = {"from": src, "to": rec["name"], "learnt_factors_on_eq_values": learnt, "material_set": mat,
               "uses_of_to": "f'c, E and nu of the record; tensile strain and density of its set; none of its C, mu or ft",
               "predicted": {q: {"mean": sim[q]["mean"], "sd": sim[q]["sd"]} for q in det.QUANTITIES},
               "measured": measured,
               "error_rel": {q: sim[q]["mean"] / measured[q] - 1.0 for q in det.QUANTITIES},
               "radius_mm": spec["radius"], "seeds": stage_cfg.seeds, "runs": tests.runs, "wall_s": time.time() - t0,
               "determination": str(p), "provenance": {**provenance(rec["name"], loaded, cfg_path),
                                                       "from_config_key": from_summary.get("provenance", {}).get("config_key")}}
    write_json(out / "summary.json", summary)
    print(f"predict {src} -> {rec['name']}: " + ", ".join(
        f"{q} {sim[q]['mean']:.3f} vs {measured[q]:.3f} ({100 * summary['error_rel'][q]:+.1f} %)" for q in det.QUANTITIES))
    return summary


def ship(records, cfg_path="configs/determine.json"):
    """Copy the user's finished determinations of `records` and the predictions between them into
    materials/determined/, the sets a fresh clone's study runs (a record with no determination of
    its own keeps the shipped one); each must be current (its model version and config key those
    of now) and determined."""
    loaded, todo = load_config(cfg_path), []
    for rec in records:
        p, s = determination_summary("determine", rec)   # the user's own, else the one shipped already (kept if current)
        if p is None:
            raise ConfigError("make ship-determinations", "RECORDS", f"determined records (run: make determine RECORD={rec})", rec)
        want = {"model_version": MODEL_VERSION, "config_key": determination_key(rec, loaded, cfg_path)}
        have = {k: s.get("provenance", {}).get(k) for k in want}
        if have != want or s["verdict"] != "determined":
            raise ConfigError(str(p), "provenance", f"a determination of the current model and config ({want}) that "
                              f"met its record (rerun: make determine RECORD={rec})", {**have, "verdict": s["verdict"]})
        todo.append((p, SHIPPED / "determine" / f"{rec}.json"))
        for dst in records:
            q = results_root() / "predict" / f"{rec}-to-{dst}" / "summary.json"
            if dst != rec and q.exists():
                ps = json.loads(q.read_text())
                if ps.get("provenance", {}).get("from_config_key") != want["config_key"]:
                    raise ConfigError(str(q), "provenance.from_config_key", f"a prediction from the shipped determination "
                                      f"(rerun: make predict FROM={rec} TO={dst})", ps.get("provenance"))
                todo.append((q, SHIPPED / "predict" / f"{rec}-to-{dst}.json"))
    for src, dst in todo:
        if src.resolve() == dst.resolve():
            print(f"kept {dst} (shipped and current)")
            continue
        dst.parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(src, dst)
        print(f"shipped {src} -> {dst}")
