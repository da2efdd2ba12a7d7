"""The determination's statistics on a model with known truth (no YADE): the solve finds the
factors that meet the target, Broyden refines a wrong Jacobian, intervals cover the truth."""
import numpy as np
import pytest

from inverse.numbers import determination as det
from inverse.runs.determination_config import DeterminationConfig

A = np.array([[0.6, 0.1, 0.5], [0.05, 0.9, 0.0], [0.0, 0.0, 1.0]])   # d log q / d log k, like the shear test's
Q0 = np.log([4.0, 0.5, 1.9])


def model(logk, rng=None, n=4, sd=0.02, A=A):
    """Per-seed macro dict of a mildly non-linear model with seed scatter."""
    q = Q0 + A @ logk + 0.1 * logk ** 2
    noise = rng.normal(0, sd, (n, 3)) if rng is not None else np.zeros((n, 3))
    v = np.exp(q + noise)
    return {k: v[:, i] for i, k in enumerate(det.QUANTITIES)}


def test_per_seed_macro_fits_the_friction_line():
    shear = {1: {0.0: 4.0, 2.0: 5.0}, 2: {0.0: 4.2, 2.0: 5.4}}
    m = det.per_seed_macro(shear, {1: 2.0, 2: 2.2})
    assert m["mu"] == pytest.approx([0.5, 0.6]) and m["peak_tau"] == pytest.approx([4.0, 4.2])


def test_determination_recovers_the_truth_and_covers_it():
    rng = np.random.default_rng(5)
    truth = np.log([1.4, 0.8, 1.2])
    target = np.exp(Q0 + A @ truth + 0.1 * truth ** 2)
    d = 0.2
    center = model(np.zeros(3), rng)
    steps = {p: model(d * np.eye(3)[j], rng) for j, p in enumerate(det.PARAMETERS)}
    J = det.jacobian(center, steps, d)
    assert J == pytest.approx(A, abs=0.15)
    lq = np.log([np.mean(center[q]) for q in det.QUANTITIES])
    lk = np.zeros(3)
    for _ in range(4):   # solve on the surrogate, rerun, secant update
        new, at_bound, _ = det.solve(J, lq, lk, np.log(target), (0.2, 5.0))
        m = model(new)
        new_lq = np.log([np.mean(m[q]) for q in det.QUANTITIES])
        J = det.broyden(J, new - lk, new_lq - lq)
        lk, lq = new, new_lq
    assert not at_bound and np.exp(lk) == pytest.approx(np.exp(truth), rel=0.01)
    lo, hi, _ = det.intervals(J, lk, [0.05, 0.1, 0.05])
    assert np.all(lo < np.exp(truth)) and np.all(np.exp(truth) < hi)


def test_a_secant_through_seed_noise_keeps_the_jacobian_row():
    """The failure seen at full size (make determine RECORD=paper-wc0.6 with a pooled resolution ratio,
    checks 1 and 2, seeds 21-24, their values here): a 3 % step in the factors, and mu's 4-seed mean
    rose 0.479 -> 0.508 where the Jacobian predicts a fall, within mu's seed scatter. The plain secant
    reads that as the response and rewrites the mu row (the next check raised the friction factor
    from 0.586 to 0.791 and missed at mu 0.577); the gated one keeps it."""
    J = np.array([[0.824, 0.076, 0.131], [1.039, 2.794, 2.854], [0.0, 0.0, 1.010]])   # paper-wc0.6's 5 mm Jacobian
    dk = np.log([1.534 / 1.490, 0.586 / 0.604, 1.388 / 1.413])
    old = {"peak_tau": [5.223, 5.160, 5.697, 5.107], "mu": [0.633, 0.456, 0.156, 0.669], "ft": [2.492, 2.862, 2.570, 2.868]}
    new = {"peak_tau": [5.550, 5.190, 5.615, 5.177], "mu": [0.502, 0.517, 0.351, 0.661], "ft": [2.432, 2.811, 2.548, 2.855]}
    dq = np.log([np.mean(new[q]) / np.mean(old[q]) for q in det.QUANTITIES])
    se = det.paired_log_se(new, old, 4)
    assert det.SECANT_Z * se[1] > abs(dq[1] - J[1] @ dk) > 0.15   # the move is against J, and within the noise
    assert det.broyden(J, dk, dq, se)[1] == pytest.approx(J[1])
    assert abs(det.broyden(J, dk, dq)[1, 0] - J[1, 0]) > 1.0   # the plain secant rewrites the mu row


def test_a_secant_beyond_the_noise_still_corrects_the_jacobian():
    J = np.eye(3)
    dk = np.array([0.1, 0.0, 0.0])
    truth = np.array([[2.0, 0, 0], [0, 1, 0], [0, 0, 1]])
    se = np.array([0.01, 0.01, 0.01])
    gated = det.broyden(J, dk, truth @ dk, se)
    assert gated @ dk == pytest.approx(truth @ dk)   # the secant condition holds where the change is real
    assert gated[1:] == pytest.approx(J[1:])


def test_a_target_out_of_reach_stops_at_a_bound():
    J = np.eye(3)
    x, at_bound, resid = det.solve(J, np.zeros(3), np.zeros(3), np.log([100.0, 1.0, 1.0]), (0.2, 5.0))
    assert at_bound == ["cohesion"] and resid > 1.0


def test_capped_step_keeps_direction():
    s = det.capped([0.9, -0.3, 0.0], 0.3)
    assert s == pytest.approx([0.3, -0.1, 0.0])
    assert det.capped([0.1, 0.2], 0.3) == pytest.approx([0.1, 0.2])


def test_interval_quantile_is_students_for_a_scatter_from_few_seeds():
    """Identity Jacobian: the interval is exp(+-q sd) with q = 1.96 for a known scatter and
    Student's 97.5 % quantile for one estimated from dof + 1 seeds (3.182 for 4)."""
    lo, hi, sd = det.intervals(np.eye(3), np.zeros(3), [0.1, 0.1, 0.1])
    assert np.log(hi) == pytest.approx(1.959964 * 0.1 * np.ones(3))
    lo, hi, sd = det.intervals(np.eye(3), np.zeros(3), [0.1, 0.1, 0.1], dof=3)
    assert np.log(hi) == pytest.approx(3.182446 * 0.1 * np.ones(3), rel=1e-6)
    assert np.log(lo) == pytest.approx(-np.log(hi))


class FakeTests:
    """determine.search's simulator, from `model` with a resolution bias: this specimen's log q
    is the coarse one's plus `bias`."""

    def __init__(self, base, bias=np.zeros(3), A=A):
        self.base, self.bias, self.labels, self.A = base, np.asarray(bias), [], A

    def run(self, mats, label, effect=None):
        self.labels.append(label)
        out = []
        for m in mats:
            m0 = model(np.log([m[p] / self.base[p] for p in det.PARAMETERS]), np.random.default_rng(len(self.labels)), A=self.A)
            out.append({q: v * np.exp(self.bias[i]) for i, (q, v) in enumerate(m0.items())})
        return out


def refine_problem():
    """A record set, its target from the model at known factors, its noise and a search config."""
    base = {"cohesion": 5.0, "friction": 0.5, "ft": 2.0, "name": "b"}
    truth = np.log([1.3, 0.8, 1.1])
    target = dict(zip(det.QUANTITIES, np.exp(Q0 + A @ truth + 0.1 * truth ** 2)))
    noise = {q: 0.02 * v for q, v in target.items()}
    cfg = DeterminationConfig.of({"log_step": 0.2, "bounds": [0.05, 5.0], "max_log_step": 0.3, "max_iterations": 6,
                                  "tolerance": {"peak_tau": 0.03, "mu": 0.03, "ft": 0.03}})
    return base, target, noise, cfg


def test_a_records_own_scatter_is_relative_to_its_value_where_the_target_is_missed():
    """A record whose friction slope is a tenth of what any factor in range gives (an effect that
    flattens the series): the scatter of its 3 specimens (the simulated seeds' sd / sqrt(3)) is
    scatter of log(record), so relative to the record's value, ten times its share at the simulated mean."""
    from inverse.runs.determination import search
    base, target, noise, cfg = refine_problem()
    target["mu"], noise["mu"] = 0.1 * target["mu"], 0.1 * noise["mu"]
    r = search(FakeTests(base), base, target, noise, cfg.replace(bounds=[0.5, 2.0]), "c", "coarse", specimens=3)
    sim = r["sim"]["mu"]
    assert "mu" in r["unmet"] and sim["mean"] > 5 * target["mu"]
    own = sim["sd"] / np.sqrt(3) / target["mu"]
    assert r["sd_logq"][1] == pytest.approx(np.linalg.norm([sim["sd_of_mean"] / sim["mean"], noise["mu"] / target["mu"], own]))
    assert own > 5 * sim["sd"] / np.sqrt(3) / sim["mean"]


def coarse_start(coarse):
    """What determine() hands the finer stage: the coarse answer, its Jacobian and log means there."""
    return coarse["logk"], coarse["J"], np.log([coarse["sim"][q]["mean"] for q in det.QUANTITIES])


def test_refine_on_a_biased_specimen_starts_from_the_coarse_answer_and_meets_the_target():
    """The coarse search meets the target on its specimen; the finer one, 8-12 % off in log q,
    starts with the coarse answer as its first check (no Jacobian runs) and ends within tolerance."""
    from inverse.runs.determination import search
    base, target, noise, cfg = refine_problem()
    coarse = search(FakeTests(base), base, target, noise, cfg, "c", "coarse")
    assert coarse["within"]
    fine_tests = FakeTests(base, bias=[0.12, -0.08, 0.1])
    fine = search(fine_tests, base, target, noise, cfg.replace(max_iterations=4), "f", "fine",
                  start=coarse_start(coarse))
    assert not any("Jacobian" in lb for lb in fine_tests.labels)
    assert fine["history"][0]["factors"] == pytest.approx(dict(zip(det.PARAMETERS, np.exp(coarse["logk"]))))
    assert not fine["history"][0]["misfit"]["peak_tau"]["within"]   # the bias shows at the first check
    assert fine["within"] and len(fine["history"]) >= 2
    assert np.all(np.abs(fine["logk"] - coarse["logk"]) > 0.02)     # the finer specimen moved every factor


def test_a_known_resolution_ratio_aims_the_first_fine_check_at_the_target():
    """With the finer specimen's true ratio (exp(bias)), the first check is one step from the coarse
    answer to target / ratio on the coarse Jacobian: it meets at once, where the coarse answer as it
    is misses; the ratio it measured (fine means over the coarse surrogate there) is the bias."""
    from inverse.runs.determination import search
    base, target, noise, cfg = refine_problem()
    coarse = search(FakeTests(base), base, target, noise, cfg, "c", "coarse")
    bias = np.array([0.12, -0.08, 0.1])
    ratio = dict(zip(det.QUANTITIES, np.exp(bias)))
    fine = search(FakeTests(base, bias=bias), base, target, noise, cfg.replace(max_iterations=4, resolution_ratio=ratio),
                  "f", "fine", start=coarse_start(coarse))
    assert fine["within"] and len(fine["history"]) == 1
    assert np.all(np.abs(np.log(list(fine["history"][0]["factors"].values())) - coarse["logk"]) > 0.02)
    seen = fine["resolution_ratio"]
    assert seen["assumed"] == ratio and seen["seeds"] == 4
    # the model is not linear and its seeds scatter (3 %): the surrogate's ratio is the bias to a few %
    assert np.log([seen["measured"][q] for q in det.QUANTITIES]) == pytest.approx(bias, abs=0.03)
    plain = search(FakeTests(base, bias=bias), base, target, noise, cfg.replace(max_iterations=4), "f", "fine",
                   start=coarse_start(coarse))
    assert not plain["history"][0]["misfit"]["peak_tau"]["within"] and plain["resolution_ratio"]["assumed"] is None


def test_the_search_makes_its_jacobian_at_its_origin():
    """origin: the log factors of the Jacobian's centre, so the first step starts there (a start near
    the answer meets in fewer checks than one from the record's set)."""
    from inverse.runs.determination import search
    base, target, noise, cfg = refine_problem()
    seen = []

    class Recording(FakeTests):
        def run(self, mats, label, effect=None):
            seen.append((label, [m["cohesion"] / base["cohesion"] for m in mats]))
            return super().run(mats, label, effect)

    near = np.log([1.25, 0.85, 1.05])
    r = search(Recording(base), base, target, noise, cfg, "c", "coarse", origin=near)
    label, factors = seen[0]
    assert "Jacobian" in label and factors[0] == pytest.approx(1.25) and factors[1] == pytest.approx(1.25 * np.exp(0.2))
    far = search(FakeTests(base), base, target, noise, cfg, "c", "coarse")
    assert r["within"] and len(r["history"]) <= len(far["history"])


def test_a_jacobian_centre_that_meets_the_target_is_the_answer_without_a_check():
    """The centre ran every seed: it is check 0, and when it meets every target no check runs
    (make determine RECORD=paper-wc0.9 from start_factors: the centre met, checks 1-2 then missed mu)."""
    from inverse.runs.determination import search
    base, target, noise, cfg = refine_problem()
    tests = FakeTests(base)
    truth = np.log([1.3, 0.8, 1.1])
    r = search(tests, base, target, noise, cfg, "c", "coarse", origin=truth)
    assert [h["iteration"] for h in r["history"]] == [0] and r["best"] == 0 and r["within"]
    assert len(tests.labels) == 1 and "Jacobian" in tests.labels[0]
    assert r["logk"] == pytest.approx(truth)
    far = search(FakeTests(base), base, target, noise, cfg, "c", "coarse")   # from the record's set the centre misses
    assert far["history"][0]["iteration"] == 0 and not far["history"][0]["misfit"]["peak_tau"]["within"]
    assert len(far["history"]) > 1 and far["history"][far["best"]]["iteration"] > 0


def t3_cdf(t):
    """Student's t with 3 dof in closed form (not scipy's)."""
    x = t / np.sqrt(3)
    return 0.5 + (x / (1 + x * x) + np.arctan(x)) / np.pi


def test_chance_to_meet_is_the_full_mean_predicted_from_the_first_seeds():
    """4 of 8 seeds: the full mean is theirs plus a t(3) error of scale sd / sqrt(8). Peak seeds
    5.0 +- 0.2 (sd 0.2309, scale 0.08165) against 5.4 +- 5 % = [5.13, 5.67]: the chance is
    F(8.206) - F(1.592) = 0.998 - 0.895 = 0.103; ft 2.0 +- 0.1 (scale 0.0408) within +-0.1:
    2 F(2.449) - 1 = 0.908; mu (an absolute tolerance) 0.43 in every seed: certain."""
    target, tol = {"peak_tau": 5.4, "mu": 0.43, "ft": 2.0}, {"peak_tau": 0.05, "mu": 0.05, "ft": 0.05}
    macro = {"peak_tau": np.array([4.8, 5.2, 4.8, 5.2]), "mu": np.full(4, 0.43), "ft": np.array([1.9, 2.1, 1.9, 2.1])}
    c = det.chances_to_meet(macro, target, tol, 8)
    scale = np.std([4.8, 5.2, 4.8, 5.2], ddof=1) / np.sqrt(8)
    assert c["peak_tau"] == pytest.approx(t3_cdf(0.67 / scale) - t3_cdf(0.13 / scale), rel=1e-6)
    assert c["peak_tau"] == pytest.approx(0.103, abs=0.001)
    assert c["ft"] == pytest.approx(2 * t3_cdf(0.1 / (scale / 2)) - 1, rel=1e-6) and c["ft"] == pytest.approx(0.908, abs=0.001)
    assert c["mu"] == 1.0
    assert det.chances_to_meet(macro, target, tol, 4)["peak_tau"] == 0.0   # all 8 of 8 ran: nothing left to vary


def test_screening_stops_a_check_whose_chance_to_meet_every_target_is_below_the_threshold():
    assert det.screened_out({"peak_tau": 0.10, "mu": 1.0, "ft": 0.74}, 0.5) == ["peak_tau"]
    assert det.screened_out({"peak_tau": 0.8, "mu": 0.8, "ft": 0.7}, 0.5) == ["ft"]  # 0.448 stops at 0.5 (the least likely),
    assert det.screened_out({"peak_tau": 0.8, "mu": 0.8, "ft": 0.7}, 0.44) == []     # not at 0.44
    assert det.screened_out({"peak_tau": 0.3, "mu": 0.4, "ft": 0.9}, 0.5) == ["peak_tau", "mu"]


class SeededFakeTests(FakeTests):
    """FakeTests over named seeds, each with its own fixed scatter at every point (paired, as
    a seed's packing is), running a subset when asked."""

    def __init__(self, base, bias, seeds):
        super().__init__(base, bias)
        self.cfg, self.seeds_run = DeterminationConfig.of({"seeds": list(seeds)}), []

    def run(self, mats, label, effect=None, seeds=None):
        seeds = sorted(seeds or self.cfg.seeds)
        self.labels.append(label)
        self.seeds_run.append(len(seeds))
        noise = np.array([np.random.default_rng(s).normal(0, 0.03, 3) for s in seeds])
        out = []
        for m in mats:
            q = model(np.log([m[p] / self.base[p] for p in det.PARAMETERS]), n=len(seeds))
            out.append({k: v * np.exp(self.bias[i] + noise[:, i]) for i, (k, v) in enumerate(q.items())})
        return out


def test_refine_screens_a_check_on_its_first_seeds_and_answers_with_a_full_one():
    """With screen_seeds 4 of 8, the first check on the biased specimen (the bias shows beyond
    tolerance and scatter) stops after 4 seeds and still steers the next step; the check that
    meets runs all 8 (the 4 again, reused by hash in the real runner), and it is the answer."""
    from inverse.runs.determination import search
    base, target, noise, cfg = refine_problem()
    coarse = search(FakeTests(base), base, target, noise, cfg, "c", "coarse")
    fine_tests = SeededFakeTests(base, [0.12, -0.08, 0.1], range(11, 19))
    fine = search(fine_tests, base, target, noise, cfg.replace(max_iterations=4, screen_seeds=4, screen_chance=0.5), "f", "fine",
                  start=coarse_start(coarse))
    first = fine["history"][0]
    assert first["seeds"] == 4 and "peak_tau" in first["screened_out"] and fine_tests.seeds_run[0] == 4
    assert fine["within"] and fine["sim"]["peak_tau"]["n"] == 8
    assert fine["history"][fine["best"]]["seeds"] == 8 and not fine["history"][fine["best"]]["screened_out"]
    assert len(fine["history"]) >= 2 and fine_tests.seeds_run[-1] == 8


def test_determined_set_file_is_a_material_set_the_study_can_load(tmp_path):
    """material.json of a determination: the scaled set minus what a set file does not hold
    (mechanisms at their default are left out, as the paper sets leave them out)."""
    import json

    from inverse.runs.determination import material_file
    from inverse.runs.simulated_tests import scaled
    from materials import params
    base = params.paper_set("0.6", "test").to_dict()
    fin = scaled(base, np.log([1.1, 0.9, 1.2]), "det-x")
    p = tmp_path / "material.json"
    p.write_text(json.dumps(material_file(fin)))
    m = params.material_set(str(p)).to_dict()
    assert m["name"] == "det-x" and m["cohesion"] == pytest.approx(1.1 * base["cohesion"])
    assert m["ft"] == pytest.approx(1.2 * base["ft"]) and m["friction"] == pytest.approx(0.9 * base["friction"])


def test_final_stage_is_the_refine_stage_or_the_search(tmp_path):
    """The refine block gives the last stage its specimen, checks, seeds and screening; without its own seeds
    it keeps the search's, and without a refine block the search is the last stage."""
    import json

    from inverse.runs.determination_config import final_stage, load_config
    from yade_scripts.cases import ROOT
    cfg, (spec, loading) = load_config(ROOT / "configs/determine.json")
    stage, (fine, fine_loading) = final_stage(cfg, (spec, loading), "determine.json")
    assert fine["radius"] == cfg.refine["specimen_overrides"]["radius"] and fine["gauge_length"] == spec["gauge_length"]
    assert fine_loading == {**loading, **cfg.refine.get("loading_overrides", {})}
    assert fine_loading["fast_factor"] == loading["fast_factor"]   # the search's overrides hold unless refine's replace them
    assert stage.seeds == cfg.refine["seeds"] and stage.max_iterations == cfg.refine["max_iterations"]
    assert stage.screen_seeds == cfg.refine["screen_seeds"]
    raw = json.loads((ROOT / "configs/determine.json").read_text())
    raw["refine"].pop("seeds")
    raw["refine"].pop("screen_seeds")   # 4 of the search's 4 seeds would screen nothing
    p = tmp_path / "det.json"
    p.write_text(json.dumps(raw))
    cfg2, base2 = load_config(p)
    assert final_stage(cfg2, base2, "det.json")[0].seeds == cfg2.seeds
    raw["refine"] = None
    p.write_text(json.dumps(raw))
    cfg3, base3 = load_config(p)
    assert final_stage(cfg3, base3, "det.json") == (cfg3, base3)


@pytest.mark.parametrize("ft_factor, out_of_reach", [(1.1, False), (40.0, True)])
def test_search_names_a_target_no_factor_in_the_bounds_reaches(ft_factor, out_of_reach):
    """One predicate for 'out of reach' (make determine's 'unreachable', the confounded validation's
    'unexplained'): ft 40 times the model's needs a factor far beyond the bound 5 (d log ft / d log T
    is 1), so ft is left out, its factor held at the start, and the peak and mu are met without it;
    1.1 times is met within the bounds."""
    from inverse.runs.determination import search, verdict_of
    base = {"cohesion": 5.0, "friction": 0.5, "ft": 2.0, "name": "b"}
    target = dict(zip(det.QUANTITIES, np.exp(Q0) * [1.0, 1.0, ft_factor]))
    cfg = DeterminationConfig.of({"log_step": 0.2, "bounds": [0.05, 5.0], "max_log_step": 0.5, "max_iterations": 6,
                                  "tolerance": {"peak_tau": 0.03, "mu": 0.03, "ft": 0.03}})
    r = search(FakeTests(base), base, target, {q: 0.02 * v for q, v in target.items()}, cfg, "s", "search")
    assert r["out_of_reach"] is out_of_reach
    assert r["unmet"] == (["ft"] if out_of_reach else [])
    assert r["held"] == ({"ft": "ft"} if out_of_reach else {})
    v = verdict_of(r, "rec.json", cfg.bounds)
    assert v == "determined" if not out_of_reach else v.startswith("unreachable") and "ft (ft held" in v and \
        "rec.json" in v and v.endswith("met: peak_tau, mu")
    if out_of_reach:
        assert r["logk"][2] == 0.0 and (r["lo"][2], r["hi"][2]) == (0.05, 5.0)   # held: not determined


J_SHEAR = np.array([[0.691, 0.044, 0.071], [0.03, 0.293, -0.435], [0.0, 0.0, 0.98]])   # the 5 mm tests' at the base set
AT_BASE = {"peak_tau": 4.218, "mu": 0.750, "ft": 1.950}                                  # their means there


@pytest.mark.parametrize("mu, held", [(0.018, {"mu": "friction"}), (0.0, {"mu": "friction"}), (0.095, {"mu": "friction"}),
                                      (0.524, {}), (0.75, {})])
def test_a_friction_slope_below_reach_holds_the_friction_factor(mu, held):
    """The confounded validation's records (14-05, 15-04, 14-00, 15-02, the base set): on the 5 mm
    tests' Jacobian, d log mu / d log friction is 0.29, so a slope of 0.095 or less is beyond the
    bound 0.05 of the friction factor (0.75 x 0.05^0.29 = 0.32), while 0.524 needs a factor of 0.29.
    The parameter held is friction, which the shear strength and ft hardly depend on, not ft, which
    moves mu the most."""
    target = {"peak_tau": 5.4, "mu": mu, "ft": 2.56}
    tol = {"peak_tau": 0.05, "mu": 0.05, "ft": 0.05}
    assert det.out_of_reach(J_SHEAR, np.log(list(AT_BASE.values())), np.zeros(3), target, tol, (0.05, 5.0)) == held


def test_a_slope_out_of_reach_no_longer_takes_the_shear_strength_with_it():
    """Record 14-05 (truth confinement at 0.75): peak 5.40, mu 0.018, ft 2.56 against the base set's
    4.22, 0.75, 1.95. Fitting the slope too spent every step on it (the trust region scales the whole
    step to the friction factor's) and ended 3 checks at peak 4.29, friction at its bound. With mu
    left out, peak and ft are met within the same 3 checks, the friction factor held at 1."""
    from inverse.runs.determination import search
    base = {"cohesion": 5.0, "friction": 0.5, "ft": 2.0, "name": "b"}
    target, tol = {"peak_tau": 5.402, "mu": 0.018, "ft": 2.564}, {"peak_tau": 0.05, "mu": 0.05, "ft": 0.05}
    cfg = DeterminationConfig.of({"log_step": 0.2, "bounds": [0.05, 5.0], "max_log_step": 0.3, "max_iterations": 3, "tolerance": tol})
    q0 = np.log(list(AT_BASE.values()))

    class Shear(FakeTests):   # the 5 mm tests' response about the base set, with seed scatter
        def run(self, mats, label, effect=None):
            self.labels.append(label)
            rng = np.random.default_rng(len(self.labels))
            return [{q: np.exp(q0[i] + J_SHEAR[i] @ lk + rng.normal(0, 0.02, 4)) for i, q in enumerate(det.QUANTITIES)}
                    for lk in (np.log([m[p] / base[p] for p in det.PARAMETERS]) for m in mats)]
    r = search(Shear(base), base, target, {q: 0.02 * max(v, 0.01) for q, v in target.items()}, cfg, "s", "14-05")
    assert r["held"] == {"mu": "friction"} and r["unmet"] == ["mu"] and r["out_of_reach"]
    assert r["fit"]["peak_tau"]["within"] and r["fit"]["ft"]["within"]
    assert np.exp(r["logk"][1]) == 1.0 and tuple(r["lo"][1:2]) + tuple(r["hi"][1:2]) == (0.05, 5.0)


def test_a_record_may_have_a_friction_slope_of_zero_but_not_a_strength_of_zero():
    from materials.errors import ConfigError
    from postprocess.experiments import targets_of
    rec = {"path": "r.json", "sigma_n": 0.0, "values": {"peak_tau": 5.0, "friction": 0.0, "ft": 2.0},
           "noise": {"peak_tau": 0.1, "friction": 0.01, "ft": 0.05}}
    assert targets_of(rec)[0]["mu"] == 0.0
    with pytest.raises(ConfigError, match="measured.peak_tau"):
        targets_of({**rec, "values": {**rec["values"], "peak_tau": 0.0}})


def test_a_screening_runs_the_same_cases_its_full_check_reuses(tmp_path):
    """The first seeds of a check are the same cases (same hashes) as in the check over all seeds,
    so a full check after a screening runs only the other seeds."""
    from inverse.runs.determination_config import final_stage, load_config
    from inverse.runs.simulated_tests import Tests
    from materials import params
    from yade_scripts.cases import ROOT
    cfg, (spec, loading) = load_config(ROOT / "configs/determine.json")
    stage, (fine, fine_loading) = final_stage(cfg, (spec, loading), "determine.json")
    tests = Tests(stage, fine, fine_loading, tmp_path)
    mat = {**params.paper_set("0.6", "test").to_dict(), "name": "det-x"}
    screen = sorted(stage.seeds)[:stage.screen_seeds]
    ids = [c["case_id"] for c in tests.cases(mat, seeds=screen)]
    every = [c["case_id"] for c in tests.cases(mat)]
    assert len(ids) == 3 * len(screen) and set(ids) < set(every) and len(every) == 3 * len(stage.seeds)


def test_report_gives_each_screened_check_its_chance_to_meet(tmp_path):
    """The iterations table has a chance_to_meet column: the product of a screened check's chances
    (0.27 x 0.56 x 0.81 = 0.122), '-' for a check that ran all its seeds without a screening."""
    from inverse.pages.determination import write_report
    sim = {"peak_tau": 4.15, "mu": 0.55, "ft": 2.12}
    fac = dict(zip(det.PARAMETERS, [1.4, 0.5, 1.4]))
    checks = [{"iteration": 1, "factors": fac, "simulated": sim, "seeds": 4, "screened_out": ["peak_tau"],
               "chances_to_meet": {"peak_tau": 0.27, "mu": 0.56, "ft": 0.81}},
              {"iteration": 2, "factors": fac, "simulated": sim, "seeds": 8, "screened_out": [], "chances_to_meet": None}]
    s = {"record": "r", "verdict": "determined", "runs": 3, "wall_s": 10.0, "runs_used": 3, "cpu_s": 60.0,
         "specimen": {"radius_mm": 2.5, "seeds": list(range(8)), "lateral_stress": [2.0],
                      "tension_block_mm": {"width": 200.0, "height": 300.0}},
         "targets": sim, "noise": {q: 0.1 for q in sim}, "simulated": {q: {"mean": v, "sd": 0.1, "n": 8} for q, v in sim.items()},
         "parameters": {p: {"value": 1.0, "lo": 0.9, "hi": 1.1, "factor": 1.0, "unit": "-"} for p in det.PARAMETERS},
         "base_set": {"name": "b", **{p: 1.0 for p in det.PARAMETERS}}, "strength_cov": {"value": 0.1, "why": "x"},
         "stages": [{"radius_mm": 5.0, "iterations": checks[1:]}, {"radius_mm": 2.5, "iterations": checks}]}
    write_report(tmp_path, s)
    rows = [ln for ln in (tmp_path / "index.md").read_text().splitlines() if ln.startswith("| 2.5 ") or ln.startswith("| 5 ")]
    assert [r.split(" | ")[3] for r in rows] == ["-", "0.12", "-"]
    assert "<th>chance_to_meet</th>" in (tmp_path / "index.html").read_text()
    assert "Full size over" not in (tmp_path / "index.md").read_text()   # a summary from before the ratio was kept
    s["stages"][-1]["resolution_ratio"] = {"assumed": {"peak_tau": 0.927, "mu": 1.0, "ft": 0.984}, "seeds": 4,
                                           "measured": {"peak_tau": 0.9301, "mu": 1.0384, "ft": 0.9753}}
    write_report(tmp_path, s)
    line = next(ln for ln in (tmp_path / "index.md").read_text().splitlines() if ln.startswith("Full size over"))
    assert "(4 seeds" in line and "peak_tau 0.930 (assumed 0.927)" in line and "ft 0.975 (assumed 0.984)" in line


def test_report_says_which_parameter_a_target_out_of_reach_leaves_undetermined(tmp_path):
    from inverse.pages.determination import write_report
    sim = {"peak_tau": 5.4, "mu": 0.75, "ft": 2.56}
    s = {"record": "r", "verdict": "unreachable within the bounds [0.05, 5.0]: mu (friction held ...)", "runs": 3,
         "wall_s": 10.0, "specimen": {"radius_mm": 5.0, "seeds": [1, 2, 3, 4], "lateral_stress": [2.0],
                                      "tension_block_mm": {"width": 200.0, "height": 300.0}},
         "targets": {**sim, "mu": 0.0}, "noise": {q: 0.1 for q in sim},
         "simulated": {q: {"mean": v, "sd": 0.1, "n": 4} for q, v in sim.items()},
         "parameters": {p: {"value": 1.0, "lo": 0.9, "hi": 1.1, "factor": 1.0, "unit": "-"} for p in det.PARAMETERS},
         "base_set": {"name": "b", **{p: 1.0 for p in det.PARAMETERS}}, "strength_cov": {"value": 0.1, "why": "x"},
         "stages": [{"radius_mm": 5.0, "iterations": [], "held": {"mu": "friction"}}]}
    write_report(tmp_path, s)
    rows = {ln.split(" | ")[0].strip("| "): ln for ln in (tmp_path / "index.md").read_text().splitlines()
            if ln.startswith("| cohesion") or ln.startswith("| friction")}
    assert rows["friction"].endswith("no: mu out of reach, held at its start |") and rows["cohesion"].endswith("yes |")


def test_a_tension_case_is_named_by_its_block_and_stays_one_under_an_effect(tmp_path):
    """The tension test's block is part of its case's hash: a config with another block runs its own
    tension tests instead of reusing the first block's. An effect on it gives a tension case again."""
    from inverse.runs.determination_config import load_config
    from inverse.runs.simulated_tests import Tests, with_effect
    from materials import params
    from yade_scripts.cases import ROOT
    cfg, (spec, loading) = load_config(ROOT / "configs/determine.json")
    mat = {**params.paper_set("0.6", "test").to_dict(), "name": "det-x"}
    tension = lambda c: [x for x in Tests(c, spec, loading, tmp_path).cases(mat) if x.get("test") == "tension"]  # noqa: E731
    a = tension(cfg)
    b = tension(cfg.replace(tension={**cfg.tension, "height": cfg.tension["height"] / 2}))
    assert len(a) == len(cfg.seeds) and all("-tension-" in c["case_id"] for c in a + b)
    assert not {c["case_id"] for c in a} & {c["case_id"] for c in b}
    e = with_effect(a[0], "heterogeneity", 1.0)
    assert e["test"] == "tension" and e["tension"] == cfg.tension and "-tension-" in e["case_id"]
    assert e["case_id"] != a[0]["case_id"] and e["effect"] == {"name": "heterogeneity", "magnitude": 1.0}
