"""The simulated tests of a material set over seeds (one-plane shear at sigma_n = 0 and at the
friction series' stresses, direct tension), run on the study's sweep runner and reused by hash."""
import numpy as np

from inverse.numbers import determination as det
from inverse.runs import effects, shipped_runs
from materials import params
from yade_scripts.cases import as_test, make_case, tension_case
from yade_scripts.study import run_sweep


class Tests:
    """The simulated tests of one material set over the seeds: shear at sigma_n = 0 and at the
    friction series' stresses, and direct tension."""

    def __init__(self, cfg, spec, loading, runs_dir):
        self.cfg, self.spec, self.loading, self.dir = cfg, spec, loading, runs_dir
        self.runs = 0                    # simulations this invocation ran
        self.used, self.cpu_s = set(), 0.0   # every simulation the answer rests on (reused ones too), their run time

    def cases(self, mat, effect=None, seeds=None):
        """The cases of one material set over `seeds` (the config's if None); effect (name, u):
        every case with it (materials/effects.json)."""
        out = []
        for seed in seeds or self.cfg.seeds:
            sp = {**self.spec, "seed": seed}
            for sn in [0.0] + list(self.cfg.lateral_stress):
                c = make_case(self.cfg.name, "determine", mat, {**sp, "lateral_stress": sn}, self.loading)
                c["series_sigma_n"] = sn   # its place in the friction series, whatever an effect does to the specimen
                out.append(c)
            out.append(tension_case(make_case(self.cfg.name, "tension", mat, {**sp, "lateral_stress": 0.0}, self.loading),
                                    self.cfg.tension))
        if effect:
            out = [with_effect(c, *effect) for c in out]
        return out

    def run(self, mats, label, effect=None, seeds=None):
        """Per-seed macro values of each material set (dicts, in seed order), running what is not
        finished; over `seeds` (the config's if None)."""
        groups = [self.cases(m, effect, seeds) for m in mats]
        self.sweep([c for g in groups for c in g], label)
        return [self.macro(g) for g in groups]

    def run_groups(self, groups, label):
        """Every case of several (material set, effect or None) in one sweep, so that no core idles
        between them; each group's values are then read by `run` without a run."""
        self.sweep([c for mat, effect in groups for c in self.cases(mat, effect)], label)

    def sweep(self, cases, label):
        """Run the cases neither finished nor shipped; a failed one stops here."""
        results, todo = run_sweep(shipped_runs.to_run(self.dir, cases), self.dir, self.cfg.workers, self.cfg.scheduler,
                                  label=label)
        self.runs += len(todo)
        bad = [r["case_id"] for r in results if r["status"] == "failed"]
        if bad:
            raise RuntimeError(f"{len(bad)} simulation(s) failed: {bad[:3]} (see {self.dir}/<case>/log.txt)")

    def macro(self, group):
        shear, tension = {}, {}
        for c in group:
            r = shipped_runs.run_values(self.dir, c)
            if c["case_id"] not in self.used:
                self.used.add(c["case_id"])
                self.cpu_s += r["wall_time_s"]
            seed = c["specimen"]["seed"]
            if c.get("test") == "tension":
                tension[seed] = r["ft"] / params.MPA
            else:
                sn = c.get("series_sigma_n", c["specimen"]["lateral_stress"])
                shear.setdefault(seed, {})[float(sn)] = r["peak_tau"] / params.MPA
        return det.per_seed_macro(shear, tension)


def with_effect(case, name, u):
    """A determination case with effect `name` at magnitude u, named by its new hash."""
    c = effects.apply(case, name, u)
    out = as_test(make_case(c["study"], c["series"], c["material"], c["specimen"], c["loading"]), case.get("tension"))
    if "series_sigma_n" in case:
        out["series_sigma_n"] = case["series_sigma_n"]
    out["effect"] = {"name": name, "magnitude": u}
    return out


def scaled(mat, logk, name):
    """The material set with each parameter multiplied by its factor exp(logk)."""
    m = dict(mat)
    for p, lk in zip(det.PARAMETERS, logk):
        m[p] = mat[p] * float(np.exp(lk))
    m["name"] = name
    return m
