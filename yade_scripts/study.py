"""Run a study: every case on a Dask cluster (local by default), then the report.

Usage: /usr/bin/python3 -m yade_scripts.study STUDY.json [--rerun] [--scheduler ADDRESS]
Finished cases (run.json with completed = true and the same config hash) are reused. A case folder
left incomplete by a crash or a kill is moved aside with a timestamp, never overwritten; --rerun
moves finished ones aside too."""
import argparse
import json
import os
import subprocess
import sys
import time
from pathlib import Path

from materials.errors import ConfigError
from postprocess.results_io import RESULTS, move_aside, write_json
from yade_scripts.cases import resolve_study

PY = "/usr/bin/python3"
PROGRESS_EVERY_S = 15   # how often the study terminal shows each running case's latest progress line
ROOT = Path(__file__).resolve().parent.parent


def case_done(folder):
    try:
        return json.loads((folder / "run.json").read_text()).get("completed") is True
    except (OSError, json.JSONDecodeError):
        return False


def run_case(case, folder):
    """One case in its own YADE process (YADE's scene is global per process)."""
    folder = Path(folder)
    if case_done(folder):
        return {"case_id": case["case_id"], "status": "done"}
    if folder.exists():
        move_aside(folder)   # an interrupted attempt: keep it, start clean
    folder.mkdir(parents=True)
    (folder / "case.json").write_text(json.dumps(case, indent=2))
    env = {**os.environ, "OMP_NUM_THREADS": "1", "PYTHONPATH": str(ROOT)}
    with open(folder / "log.txt", "w") as log:
        p = subprocess.run([PY, "-m", "yade_scripts.shear_test", str(folder / "case.json"), str(folder)],
                           stdout=log, stderr=subprocess.STDOUT, env=env, cwd=str(ROOT))
    if p.returncode != 0 or not case_done(folder):
        write_json(folder / "failed.json", {"returncode": p.returncode, "log": str(folder / "log.txt")})
        return {"case_id": case["case_id"], "status": "failed", "returncode": p.returncode}
    return {"case_id": case["case_id"], "status": "ran"}


def running_progress(out, case_ids):
    """The latest progress line of each case that is running now (from its log.txt)."""
    lines = []
    for cid in case_ids:
        log = out / cid / "log.txt"
        if log.exists() and not case_done(out / cid):
            tail = [ln for ln in log.read_text(errors="replace").splitlines() if ln.startswith("  [")]
            if tail:
                lines.append(tail[-1])
    return lines


def run_sweep(cases, out, workers, scheduler=None, rerun=False, label="sweep", runner=run_case):
    """Run every case not finished yet on a Dask cluster; print progress; return (results, todo).

    A case whose worker dies is retried (retries=2) on another worker; the others are kept."""
    todo = []
    for c in cases:
        f = out / c["case_id"]
        if rerun and case_done(f):
            move_aside(f)
        if not case_done(f):
            todo.append(c)
    t0 = time.time()
    print(f"{label}: {len(cases)} cases, {len(todo)} to run ({len(cases) - len(todo)} finished before, reused)", flush=True)
    results = []
    if todo:
        from distributed import Client, LocalCluster, wait
        cluster = None if scheduler else LocalCluster(n_workers=workers, threads_per_worker=1,
                                                      processes=True, dashboard_address=":0")   # any free port: no clash warning
        client = Client(scheduler or cluster)
        try:
            futs = [client.submit(runner, c, str(out / c["case_id"]), key=c["case_id"], retries=2, pure=False)
                    for c in todo]
            pending, n = set(futs), 0
            while pending:
                try:
                    done, pending = wait(pending, timeout=PROGRESS_EVERY_S, return_when="FIRST_COMPLETED")
                except TimeoutError:   # distributed raises instead of returning on a timeout
                    done = set()
                for fut in done:
                    n += 1
                    r = fut.result()
                    results.append(r)
                    extra = ""
                    if r["status"] != "failed":
                        info = json.loads((out / r["case_id"] / "run.json").read_text())
                        extra = f"peak tau {info['peak_tau'] / 1e6:.3f} N/mm2, {info['wall_time_s']:.0f} s"
                    print(f"[{n}/{len(todo)}] {r['status']:6s} {r['case_id']}  {extra}  ({time.time() - t0:.0f} s)",
                          flush=True)
                if not done:
                    for line in running_progress(out, [f.key for f in pending]):
                        print(line, flush=True)
        finally:
            client.close()
            if cluster:
                cluster.close()
    return results, todo


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("study")
    ap.add_argument("--rerun", action="store_true", help="move finished cases aside and run them again")
    ap.add_argument("--scheduler", help="address of a running Dask scheduler (default: a local cluster)")
    ap.add_argument("--no-report", action="store_true")
    a = ap.parse_args(argv)
    try:
        study, cases = resolve_study(a.study)
    except ConfigError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    out = RESULTS / study["name"]
    out.mkdir(parents=True, exist_ok=True)
    write_json(out / "study.json", {"study": study, "cases": [c["case_id"] for c in cases]})
    t0 = time.time()
    results, todo = run_sweep(cases, out, int(study["workers"]), a.scheduler or study.get("scheduler"),
                              rerun=a.rerun, label=f"study '{study['name']}'")
    failed = [r for r in results if r["status"] == "failed"]
    write_json(out / "timing.json", {"wall_time_s": time.time() - t0, "cases_run": len(todo)})
    if not a.no_report:
        from postprocess import report
        report.build(study["name"])
    if failed:
        print(f"{len(failed)} case(s) failed: {[r['case_id'] for r in failed]} (see their log.txt)", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
