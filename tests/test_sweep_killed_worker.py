"""The sweep runner survives a killed Dask worker: the lost run is retried, the others are kept."""
import json
from pathlib import Path

from yade_scripts.study import run_sweep


def test_killed_worker_runs_are_retried_and_finished_ones_kept(tmp_path):
    def runner(case, folder):
        import os
        import time
        folder = Path(folder)
        if (folder / "run.json").exists():   # as run_case: a result lost with its worker is not redone
            return {"case_id": case["case_id"], "status": "done"}
        folder.mkdir(parents=True, exist_ok=True)
        with open(folder / "attempts.txt", "a") as f:
            f.write("x")
        if case["kill"] and len((folder / "attempts.txt").read_text()) == 1:
            os._exit(1)   # the worker process dies mid-run, as under `kill -9`
        time.sleep(0.2)
        (folder / "run.json").write_text(json.dumps({"completed": True, "peak_tau": 1e6, "wall_time_s": 0.2}))
        return {"case_id": case["case_id"], "status": "ran"}

    cases = [{"case_id": f"c{i}", "kill": i == 2} for i in range(5)]
    results, todo = run_sweep(cases, tmp_path, workers=2, label="chaos", runner=runner)
    assert len(todo) == 5 and sorted(r["case_id"] for r in results) == [f"c{i}" for i in range(5)]
    attempts = {c["case_id"]: len((tmp_path / c["case_id"] / "attempts.txt").read_text()) for c in cases}
    assert attempts["c2"] == 2                                       # lost once, retried once
    assert all(n == 1 for k, n in attempts.items() if k != "c2")    # nothing finished was redone
    again, todo2 = run_sweep(cases, tmp_path, workers=1, label="again", runner=runner)
    assert todo2 == [] and again == []                               # a rerun reuses every finished case


def test_a_second_sweep_on_one_folder_is_refused(tmp_path):
    import pytest
    from yade_scripts.study import FolderBusy, folder_lock
    with folder_lock(tmp_path / ".sweep.lock"):
        with pytest.raises(FolderBusy) as e:
            run_sweep([{"case_id": "c0"}], tmp_path, workers=1, label="second", runner=lambda c, f: None)
    assert "in use by another run" in str(e.value) and f"pid {__import__('os').getpid()}" in str(e.value)
    with folder_lock(tmp_path / ".sweep.lock"):   # released with the first holder
        pass


def test_an_unwritable_folder_gives_failed_not_a_traceback(tmp_path):
    """A results path that cannot be a folder (here: under a file; as for a full disk or no
    permission, mkdir fails): the case is reported failed with the reason, nothing raises."""
    from yade_scripts.study import run_case
    (tmp_path / "file").write_text("")
    r = run_case({"case_id": "x"}, tmp_path / "file" / "x")
    assert r["status"] == "failed" and "file" in r["error"]


def test_a_worker_dropped_for_a_stalled_heartbeat_is_replaced(tmp_path, capsys):
    """A worker process stopped longer than the scheduler's heartbeat limit (as when the machine is
    suspended) is dropped by the scheduler and shuts itself down when it resumes; the sweep starts a
    new one, so the rest of the sweep runs on as many workers as asked, and every case finishes."""
    import dask

    def runner(case, folder):
        import os
        import subprocess
        import time
        folder = Path(folder)
        folder.mkdir(parents=True, exist_ok=True)
        with open(folder / "pids.txt", "a") as f:
            f.write(f"{os.getpid()}\n")
        if case["stall"] and not (folder.parent / "stalled").exists():
            (folder.parent / "stalled").write_text("")
            subprocess.Popen(["sh", "-c", f"kill -STOP {os.getpid()}; sleep 8; kill -CONT {os.getpid()}"])
            time.sleep(9)
        time.sleep(0.5)
        (folder / "run.json").write_text(json.dumps({"completed": True, "peak_tau": 1e6, "wall_time_s": 0.5}))
        return {"case_id": case["case_id"], "status": "ran"}

    cases = [{"case_id": f"c{i:02d}", "stall": i == 0} for i in range(40)]
    with dask.config.set({"distributed.scheduler.worker-ttl": "1s", "distributed.deploy.lost-worker-timeout": "0.2s"}):
        results, todo = run_sweep(cases, tmp_path, workers=2, label="stall", runner=runner)
    assert sorted(r["case_id"] for r in results) == [c["case_id"] for c in cases]
    pids = {p for c in cases for p in (tmp_path / c["case_id"] / "pids.txt").read_text().split()}
    assert len(pids) == 3   # the two first workers and the one started for the dropped one
    assert capsys.readouterr().out.count("worker(s) lost") == 1   # said once, not on every pass while it starts
