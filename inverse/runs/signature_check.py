"""Do the confounded validation's effect signatures on its reduced specimens hold at full size?

The resolution study shows which regimes a reduced specimen reproduces without any effect; the
diagnosis also needs the change an effect makes to be the full-size change. For each listed
effect at its magnitude: per regime the diagnosis compares, the paired change (effect run minus
baseline run, same seed) on the specimen that compares it and on the full-size specimen, over the
same seeds. A signature agrees when the two mean changes differ by at most the larger of one
pooled sd of the paired changes and tolerance_rel of the full-size baseline mean (the resolution
study's rule, on the change instead of the level).

  /usr/bin/python3 -m inverse.runs.signature_check [configs/signature-check.json]

Writes results/<name>/summary.json and summary.md. The full-size runs go to results/<name>/runs/,
the reduced ones are the diagnosis library's (results/diagnosis-runs/); both reused by hash."""
import argparse
import sys

from inverse.runs import confounded as conf
from inverse.runs import effects
from inverse.runs.library import Library, runs_root
from materials.errors import ConfigError
from materials.schema import check_fields, integer, list_of, number, obj, safe_name, text, typed
from postprocess.features import FEATURES, feature_of
from postprocess.resolution_summary import agrees, feature_stats
from postprocess.results_io import results_root, write_result
from yade_scripts.cases import OVERRIDES, ROOT, read_config
from yade_scripts.specimen import load_specimen
from yade_scripts.study import FolderBusy, WorkersNotReady

SCHEMA = {
    "name": safe_name,
    "confounded": text(),   # the validation whose diagnosis is checked: its diagnosis config with its overrides
    "full_size": obj({"specimen_overrides": OVERRIDES}),
    "seeds": list_of(integer(0, 2 ** 32 - 1), 2, 50, distinct=True),   # the library's paired seeds: its runs are reused
    "effects": list_of(obj({"effect": text(), "magnitude": number(0.0, 1.0, lo_open=True)}), 1, 20),
    "tolerance_rel": number(0.0, 0.5),
    "workers": integer(1, 64),
}


SignatureCheckConfig = typed("SignatureCheckConfig", SCHEMA)


def load_config(path):
    """The check's config (typed), the diagnosis config of its validation, and the specimens."""
    src = str(path)
    cfg = SignatureCheckConfig.of(check_fields(read_config(path, src), SCHEMA, src))
    if not (ROOT / cfg.confounded).is_file():
        raise ConfigError(src, "confounded", "the path of a confounded-validation config", cfg.confounded)
    _, _, (diag, (spec, loading)) = conf.load_config(ROOT / cfg.confounded)
    names = effects.names(effects.library(), "effects")
    for j, e in enumerate(cfg.effects):
        if e["effect"] not in names:
            raise ConfigError(src, f"effects[{j}].effect", f"one of the library's effects {names}", e["effect"])
    full_spec = {**spec, **cfg.full_size["specimen_overrides"]}
    load_specimen(full_spec, f"{src} (full_size.specimen_overrides)")
    return cfg, diag, spec, loading, full_spec


def full_size_specimens(diag):
    """At full size one specimen compares every regime the diagnosis compares on its reduced ones, but
    a labelled specimen's (another load): that stays a specimen of its own, its load without its radius."""
    labelled = [{**more, "specimen_overrides": {k: v for k, v in more["specimen_overrides"].items() if k != "radius"}}
                for more in diag.further_specimens if more.get("label")]
    plain = list(diag.features) + [f for more in diag.further_specimens if not more.get("label") for f in more["features"]]
    return {"features": plain, "further_specimens": labelled}


def base_rows(lib, seeds):
    """Each seed's baseline regimes."""
    return [lib.features_of(lib.base_case(s)) for s in seeds]


def change_rows(lib, effect, u, seeds, base):
    """Per seed, the paired change the effect makes to every regime (nan where a run lacks it)."""
    return [{f: lib.features_of(lib.with_effect(effect, u, s, "sensitivity"))[f] - b[f] for f in lib.features}
            for s, b in zip(seeds, base)]


def compare(reduced, full, level, tol):
    """Per regime: the reduced and full-size change over the seeds, and whether they agree (the
    resolution study's rule, its tolerance relative to the regime's full-size level)."""
    out = {}
    for f in reduced[0]:
        r, fs = feature_stats(reduced, f), feature_stats(full, f)
        out[f] = {"reduced": r, "full_size": fs, "agrees": agrees(r, fs, tol, level[f])}
    return out


def markdown(summary):
    lines = [f"# Effect signatures at full size ({summary['full_radius_mm']:g} mm disks), seeds {summary['seeds']}", "",
             "Per regime, the paired change an effect makes (mean ± sd over the seeds) on the diagnosis specimen "
             "that compares it and at full size. Agrees (✓): the means differ by at most max(one pooled sd, "
             f"{summary['tolerance_rel']:g} x the full-size level).", ""]
    for e in summary["effects"]:
        lines += [f"## {e['effect']} at u = {e['magnitude']:g}", "",
                  "| regime | compared on (mm) | full-size level | change, reduced | change, full size | agrees |",
                  "|---|---|---|---|---|---|"]
        fmt = lambda st: "-" if st["mean"] is None else f"{st['mean']:+.4g} ± {st['sd'] or 0:.2g}"  # noqa: E731
        for f, c in e["regimes"].items():
            lines.append(f"| {f} ({FEATURES[feature_of(f)][0]}) | {summary['compared_on_mm'][f]:g} | {summary['full_level'][f]:.4g} | "
                         f"{fmt(c['reduced'])} | {fmt(c['full_size'])} | {'✓' if c['agrees'] else '✗'} |")
        lines.append("")
    return "\n".join(lines) + "\n"


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python3 -m inverse.runs.signature_check", description=__doc__.splitlines()[0])
    ap.add_argument("config", nargs="?", default="configs/signature-check.json")
    a = ap.parse_args(argv)
    try:
        cfg, diag, spec, loading, full_spec = load_config(a.config)
        out = results_root() / cfg.name
        diag_cfg = diag.replace(seeds=cfg.seeds, baseline_seeds=[], workers=cfg.workers)
        full = Library(diag_cfg.replace(**full_size_specimens(diag)), full_spec, loading, diag.material_set, out / "runs")
        reduced = Library(diag_cfg, spec, loading, diag.material_set, runs_root())
        for lib, where in ((full, "full size"), (reduced, "reduced")):   # full size first: the library may be busy
            lib.run([lib.base_case(s) for s in cfg.seeds] +
                    [lib.with_effect(e["effect"], e["magnitude"], s, "sensitivity") for e in cfg.effects for s in cfg.seeds],
                    f"signature check, {where}")
    except (ConfigError, FolderBusy, WorkersNotReady, OSError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    base = {lib: base_rows(lib, cfg.seeds) for lib in (reduced, full)}
    level = {f: feature_stats(base[full], f)["mean"] for f in full.features}
    summary = {"confounded": cfg.confounded, "seeds": cfg.seeds, "full_radius_mm": full_spec["radius"],
               "tolerance_rel": cfg.tolerance_rel, "full_level": level,
               "compared_on_mm": {f: sp["radius"] for sp, feats, _ in reduced.specimens for f in feats},
               "effects": [{**e, "regimes": compare(*[change_rows(lib, e["effect"], e["magnitude"], cfg.seeds, base[lib])
                                                      for lib in (reduced, full)], level, cfg.tolerance_rel)}
                           for e in cfg.effects]}
    write_result(out / "summary.json", summary)
    write_result(out / "summary.md", markdown(summary))
    bad = [f"{e['effect']}: {f}" for e in summary["effects"] for f, c in e["regimes"].items() if not c["agrees"]]
    print(f"signature check: {out / 'summary.md'}; differ at full size: {bad or 'none'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
