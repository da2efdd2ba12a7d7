"""The confounded validation's hidden truths: drawn over the whole configured range, then simulated
into blind records of one or more specimens."""
import numpy as np

from inverse.numbers import determination as det
from inverse.numbers import gaps as gp
from inverse.runs import simulated_tests as simt
from inverse.runs.blind import write_blind_record
from materials.errors import ConfigError
from yade_scripts.cases import check_case

PLACEMENT_SEEDS = 20   # specimen seeds tried for a truth whose aggregates must fit


def draw_cases(cfg, names, seed, n):
    """N truths: (kind, factors, effect, u, seed, noise). Parameter offsets log-uniform over the
    whole configured range; effects drawn over their whole magnitude range."""
    rng = np.random.default_rng(seed)
    n_null = int(round(cfg.fractions["null"] * n))
    n_par = int(round(cfg.fractions["parameters_only"] * n))
    kinds = (["null"] * n_null + ["parameters_only"] * n_par + ["effect"] * max(n - n_null - n_par, 0))[:n]
    rng.shuffle(kinds)
    out = []
    for i, kind in enumerate(kinds):
        factors = {p: 1.0 if kind == "null" else float(np.exp(rng.uniform(*np.log(cfg.offsets[p]))))
                   for p in det.PARAMETERS}
        effect = str(rng.choice(names)) if kind == "effect" else None
        out.append({"name": f"confounded-{seed}-{i:02d}", "kind": kind, "factors": factors, "effect": effect,
                    "magnitude": float(rng.uniform(0.0, 1.0)) if effect else 0.0,
                    "seed": int(rng.integers(10 ** 5, 10 ** 6)),
                    "noise_rel": float(rng.uniform(*cfg.noise_rel)), "noise_seed": int(rng.integers(2 ** 31))})
    return out


def truth_seeds(ans, specimens):
    """The specimens' seeds of a truth: its drawn seed, then further ones from its noise seed (so a
    record of one specimen is the one drawn)."""
    more = np.random.default_rng(ans["noise_seed"] + 3).integers(10 ** 5, 10 ** 6, specimens - 1)
    return [ans["seed"]] + [int(s) for s in more]


def truth_record(pl, ans, folder, specimens):
    """The synthetic experiment: `specimens` specimens of the truth (factors and effect), their mean
    macro values from the determination's tests and mean regimes from the diagnosis specimen, with noise."""
    mat = simt.scaled(pl.base, np.log([ans["factors"][p] for p in det.PARAMETERS]), f"truth-{ans['name']}")
    effect = (ans["effect"], ans["magnitude"]) if ans["effect"] else None
    rng = np.random.default_rng(ans["noise_seed"] + 2)
    seeds, cases = truth_seeds(ans, specimens), []
    for i in range(specimens):
        for _ in range(PLACEMENT_SEEDS):   # a specimen whose grains can be placed (the tension block has its outline)
            run = pl.lib.case_of(mat, seeds[i], "truth")
            if effect:
                run = pl.lib.add_effect(run, *effect)
            try:
                for c in run:
                    check_case(c, f"truth of {ans['name']}")
                break
            except ConfigError:
                seeds[i] = int(rng.integers(10 ** 5, 10 ** 6))
        cases.append(run)
    ans["seed"], ans["seeds"] = seeds[0], seeds
    tests = simt.Tests(pl.det_cfg.replace(seeds=seeds), pl.tests.spec, pl.tests.loading, pl.tests.dir)
    (m,) = tests.run([mat], f"{ans['name']}: truth", effect)
    pl.lib.run(cases, f"{ans['name']}: truth regimes")
    rows = gp.feature_matrix([pl.lib.features_of(r) for r in cases], pl.feats)
    values = dict(zip(pl.feats, np.nanmean(rows, 0).tolist()))
    having = dict(zip(pl.feats, np.isfinite(rows).sum(0).tolist()))   # a band forms in some specimens only
    values.update(peak_tau=float(np.mean(m["peak_tau"])), ft=float(np.mean(m["ft"])))
    rng = np.random.default_rng(ans["noise_seed"] + 1)   # the slope's own noise stream
    mu = float(np.mean(m["mu"]))
    sd = ans["noise_rel"] * abs(mu)
    friction = {"value": float(max(mu + sd * rng.standard_normal(), 0.0)), "noise": sd, "how": "synthetic friction series slope"}
    return write_blind_record(folder, values, ans, pl.base["name"], 0.0, {"friction": friction}, specimens=specimens,
                              specimens_of={f: k for f, k in having.items() if 0 < k < specimens})
