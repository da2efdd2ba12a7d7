"""A sweep starts its longest cases first, so that its last cases are short ones."""
import json
from pathlib import Path

import pytest

from yade_scripts.study import longest_first, run_sweep


def case(cid, radius, sn=0.0, test=None):
    c = {"case_id": cid, "specimen": {"radius": radius, "lateral_stress": sn}}
    if test:
        c["test"] = test
    return c


def test_finer_disks_then_shear_then_higher_lateral_stress_first():
    cases = [case("t5", 5.0, test="tension"), case("s5", 5.0), case("t25", 2.5, test="tension"),
             case("s25-sn2", 2.5, 2.0), case("s25", 2.5), case("s5-sn2", 5.0, 2.0), {"case_id": "bare"}]
    assert [c["case_id"] for c in longest_first(cases)] == ["s25-sn2", "s25", "t25", "s5-sn2", "s5", "t5", "bare"]


def test_a_slower_plate_runs_first_among_shear_tests_of_one_resolution():
    slow, fast = case("slow", 2.5), case("fast", 2.5, 2.0)
    slow["loading"], fast["loading"] = {"plate_velocity": 5.0}, {"plate_velocity": 10.0}
    assert [c["case_id"] for c in longest_first([fast, case("t", 2.5, test="tension"), slow])] == ["slow", "fast", "t"]


def test_equal_cases_keep_their_order():
    cases = [case(f"s{i}", 2.5) for i in range(5)]
    assert longest_first(cases) == cases


def test_one_worker_runs_them_in_that_order(tmp_path):
    log = tmp_path / "order.txt"

    def runner(c, folder):
        with open(log, "a") as f:
            f.write(c["case_id"] + "\n")
        Path(folder).mkdir(parents=True, exist_ok=True)
        (Path(folder) / "run.json").write_text(json.dumps({"completed": True, "peak_tau": 1e6, "wall_time_s": 0.0}))
        return {"case_id": c["case_id"], "status": "ran"}

    cases = [case(f"seed{s}-{t}", 2.5, sn, "tension" if t == "tension" else None)
             for s in range(3) for t, sn in (("sn0", 0.0), ("sn2", 2.0), ("tension", 0.0))]
    run_sweep(cases, tmp_path / "runs", workers=1, label="order", runner=runner)
    ran = log.read_text().split()
    assert ran == [c["case_id"] for c in longest_first(cases)]
    assert ran[:3] == ["seed0-sn2", "seed1-sn2", "seed2-sn2"] and ran[-3:] == [f"seed{s}-tension" for s in range(3)]


def test_the_eta_costs_each_pending_case_as_the_finished_ones_of_its_kind():
    """Hand-computed: a shear test at 2.5 mm took 100 s at 10 mm/s, so one at 20 mm/s takes 50 s; a
    tension test took 20 s; a 5 mm shear test has no finished kin and costs the mean of all (60 s
    at 10 mm/s). Shared by 2 workers: (50 + 20 + 60) / 2."""
    from yade_scripts.study import eta_s

    def c(radius, v, test=None):
        return {**({"test": test} if test else {}), "specimen": {"radius": radius}, "loading": {"plate_velocity": v}}
    finished = [(c(2.5, 10.0), 100.0), (c(2.5, 10.0, "tension"), 20.0)]
    assert eta_s(finished, [c(2.5, 20.0), c(2.5, 10.0, "tension"), c(5.0, 10.0)], 2) == pytest.approx(65.0)
    assert eta_s([], [c(2.5, 10.0)], 2) is None
