"""Records run side by side: their sweeps share one cluster and a folder's lock, each case runs once,
and a job's error stops nothing the others compute."""
import json
import threading
import time
from pathlib import Path

import pytest

from inverse.runs.side_by_side import side_by_side
from yade_scripts.study import FolderBusy, folder_lock, run_sweep, shared_sweeps


def runner(case, folder):
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    with open(folder / "attempts.txt", "a") as f:
        f.write("x")
    time.sleep(0.05)
    (folder / "run.json").write_text(json.dumps({"completed": True, "peak_tau": 1e6, "wall_time_s": 0.05}))
    return {"case_id": case["case_id"], "status": "ran"}


def test_threads_sweep_one_folder_on_one_cluster_each_case_once(tmp_path):
    out = tmp_path / "runs"
    batches = [[{"case_id": f"r{j}-c{i}"} for i in range(4)] + [{"case_id": "common"}] for j in range(4)]
    with shared_sweeps(workers=2) as usage:
        got = side_by_side(lambda b: run_sweep(b, out, workers=1, label="side", runner=runner)[0], batches)
        with pytest.raises(FolderBusy):   # held for the validation: another opener is refused
            with folder_lock(out / ".sweep.lock"):
                pass
    every = sorted({c["case_id"] for b in batches for c in b})
    ran = [cid for cid in every if (out / cid / "run.json").exists()]
    assert len(every) == 17 and ran == every   # all finished
    assert all((out / cid / "attempts.txt").read_text() == "x" for cid in ran)   # none run twice
    assert all(r["status"] == "ran" for rs in got for r in rs)
    assert usage["runs"] == 17 and usage["run_s"] == pytest.approx(17 * 0.05)   # each run counted once, by its run.json
    with folder_lock(out / ".sweep.lock"):   # released at the end
        pass


def test_results_in_order_and_the_first_error_after_every_job_ends():
    finished = []
    lock = threading.Lock()

    def job(i):
        time.sleep(0.02 * (5 - i))
        if i == 1:
            raise ValueError("record 1 failed")
        with lock:
            finished.append(i)
        return i * i

    assert side_by_side(lambda i: i * i, [3, 1, 2]) == [9, 1, 4]
    with pytest.raises(ValueError, match="record 1"):
        side_by_side(job, list(range(5)))
    assert sorted(finished) == [0, 2, 3, 4]   # the others ran to their end
    assert side_by_side(job, []) == []
