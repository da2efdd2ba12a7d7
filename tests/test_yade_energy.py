"""The energy balance (yade_scripts/model/energy.py) on check-law's small specimen, through cracking
and failure: the work in equals what the specimen holds and lost, each term read on its own, for
the plain law and with each mechanism that loses energy its own way (bars that yield and break,
bridging cracks, the link dashpots); and a force that no term books leaves a residual."""
from pathlib import Path

import pytest

check_law = pytest.importorskip("yade_scripts.model.check_law")
from materials import numerics  # noqa: E402
from yade_scripts.model.energy import EnergyLedger  # noqa: E402
from yade_scripts.model.shear_test import ShearTest  # noqa: E402
from yade import O  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
TOLERANCE = 0.02   # issue 50's target over a full-size case; the small specimen is held to the same
WEAK_BARS = {"yield_strength": 20.0, "ultimate_strain": 0.0005}   # check-law's bars that yield and break


def balance(tmp_path, monkeypatch, run, steps=4000, radius=None, hook=None):
    monkeypatch.chdir(ROOT)
    _, spec, loading, cases = check_law.load_config("configs/check-law.json")
    monkeypatch.chdir(tmp_path)   # JCFpm's crack file
    material = cases["plain" if run == "bars" else run]
    case = {"case_id": f"energy-{run}", "specimen": {**spec, **({"radius": radius} if radius else {})},
            "loading": loading, "material": material, "numerics": numerics.load(),
            **({"steel": WEAK_BARS} if run == "bars" else {})}
    st = ShearTest(case, tmp_path / "out")
    st.build()
    st.start_loading()
    ledger = EnergyLedger.of(st, 100)
    ledger.start()
    if hook:
        st.a.law.boundary.append(hook(st))
    O.run(steps, True)
    return ledger.balance(), st.a.law.counts()


@pytest.mark.parametrize("run", ["plain", "tension_softening", "dashpots"])
def test_the_work_in_is_held_or_lost(tmp_path, monkeypatch, run):
    row, counts = balance(tmp_path, monkeypatch, run)
    assert counts["tension_cutoff"] > 20 and counts["separation"] > 10, counts   # failed, not only loaded
    assert abs(row["residual"]) < TOLERANCE, row
    assert row["cracks"] > 0.05 * row["work_plate"], row
    if run == "dashpots":
        assert row["dashpots"] > 0.02 * row["work_plate"], row


def test_bars_that_yield_and_break_lose_what_the_ledger_says(tmp_path, monkeypatch):
    row, counts = balance(tmp_path, monkeypatch, "bars", steps=3000, radius=20.0)
    assert counts["steel_yield"] > 0 and counts["steel_rupture"] > 0, counts
    assert row["steel"] > 0.0 and abs(row["residual"]) < TOLERANCE, row


def test_a_force_no_term_books_leaves_a_residual(tmp_path, monkeypatch):
    """A steady push on one free disk is work the ledger does not read: the balance is short by it."""
    pushed = {"work": 0.0}

    def push(st):
        i = st.a.ids[len(st.a.ids) // 2]

        def step():
            O.forces.addF(i, (0.0, 5000.0, 0.0))
            pushed["work"] += 5000.0 * O.bodies[i].state.vel[1] * O.dt
        return step
    row, _ = balance(tmp_path, monkeypatch, "plain", steps=1500, hook=push)
    work_in = row["work_plate"] + row["work_edges"]
    assert abs(row["residual"]) > 2 * TOLERANCE, row
    assert -row["residual"] * work_in == pytest.approx(pushed["work"], rel=0.1), (row, pushed)


def test_the_tally_changes_no_step_of_the_run(tmp_path, monkeypatch):
    """The same case with the balance on and off: the same history, row for row."""
    monkeypatch.chdir(ROOT)
    _, spec, loading, cases = check_law.load_config("configs/check-law.json")
    monkeypatch.chdir(tmp_path)
    histories = []
    for interval in (0, 50):
        case = {"case_id": f"tally-{interval}", "specimen": spec, "loading": {**loading, "energy_interval": interval},
                "material": cases["plain"], "numerics": numerics.load()}
        info = ShearTest(case, tmp_path / f"out-{interval}").run(progress=False)
        histories.append(((tmp_path / f"out-{interval}" / "history.csv").read_text(), info["events_by_mode"]))
        assert (tmp_path / f"out-{interval}" / "energy.csv").exists() == bool(interval)
    assert histories[0] == histories[1]
