"""Run a study: every case on a Dask cluster (local by default), then the report.

Usage: /usr/bin/python3 -m yade_scripts.study STUDY.json [--rerun] [--scheduler ADDRESS]
Finished cases (run.json with completed = true and the same config hash) are reused. A case folder
left incomplete by a crash or a kill is moved aside with a timestamp, never overwritten; --rerun
moves finished ones aside too."""
import argparse
import contextlib
import ctypes
import fcntl
import json
import os
import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

from materials.errors import ConfigError
from postprocess.results_io import results_root, move_aside, write_json
from yade_scripts.study_cases import resolve_study

PY = "/usr/bin/python3"
PROGRESS_EVERY_S = 15   # how often the study terminal shows each running case's latest progress line
ROOT = Path(__file__).resolve().parent.parent


def case_done(folder):
    try:
        return json.loads((folder / "run.json").read_text()).get("completed") is True
    except (OSError, json.JSONDecodeError):
        return False


class FolderBusy(RuntimeError):
    """Another process holds the lock of a results folder."""


class WorkersNotReady(RuntimeError):
    """A cluster worker cannot run the package's cases."""


@contextlib.contextmanager
def folder_lock(path, wait=False):
    """An exclusive lock file held while the block runs (flock: released when its process dies)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "a+") as f:
        try:
            fcntl.flock(f, fcntl.LOCK_EX | (0 if wait else fcntl.LOCK_NB))
        except BlockingIOError:
            f.seek(0)
            raise FolderBusy(f"{path.parent} is in use by another run ({f.read().strip() or 'unknown'}); "
                             "wait for it to finish or use another results folder (DEFA_RESULTS)") from None
        f.seek(0)
        f.truncate()
        f.write(f"pid {os.getpid()} on {socket.gethostname()} since {time.strftime('%Y-%m-%d %H:%M:%S')}")
        f.flush()
        try:
            yield f
        finally:
            fcntl.flock(f, fcntl.LOCK_UN)


def _die_with_parent():
    """In the YADE child: end when the worker that started it dies (a killed worker leaves no writer)."""
    ctypes.CDLL("libc.so.6", use_errno=True).prctl(1, signal.SIGKILL)   # PR_SET_PDEATHSIG


def run_case(case, folder):
    """One case in its own YADE process (YADE's scene is global per process).

    The case's lock file (beside its folder) is held by this call and inherited by the YADE
    process, so a retry waits until no earlier attempt can still write; the YADE process is
    killed with its worker."""
    folder = Path(folder)
    try:
        with folder_lock(folder.with_name(f".{folder.name}.lock"), wait=True) as lock:
            if case_done(folder):
                return {"case_id": case["case_id"], "status": "done"}
            if folder.exists():
                move_aside(folder)   # an interrupted attempt: keep it, start clean
            folder.mkdir(parents=True)
            (folder / "case.json").write_text(json.dumps(case, indent=2))
            env = {**os.environ, "OMP_NUM_THREADS": "1", "PYTHONPATH": str(ROOT)}
            with open(folder / "log.txt", "w") as log:
                module = "yade_scripts.model.tension_test" if case.get("test") == "tension" else "yade_scripts.model.shear_test"
                p = subprocess.run([PY, "-m", module, str(folder / "case.json"), str(folder)],   # works in its folder
                                   stdout=log, stderr=subprocess.STDOUT, env=env, cwd=str(folder),
                                   preexec_fn=_die_with_parent, pass_fds=(lock.fileno(),))
            if p.returncode != 0 or not case_done(folder):
                write_json(folder / "failed.json", {"returncode": p.returncode, "log": str(folder / "log.txt")})
                return {"case_id": case["case_id"], "status": "failed", "returncode": p.returncode}
    except OSError as e:   # full disk, no permission: say so, keep a failed.json where one can be written
        msg = f"{e.filename or folder}: {e.strerror or e}"
        try:
            write_json(folder / "failed.json", {"error": msg})
        except OSError:
            pass
        return {"case_id": case["case_id"], "status": "failed", "error": msg}
    return {"case_id": case["case_id"], "status": "ran"}


def check_workers(client):
    """Every worker can import this package; else one line per worker that cannot, before any case runs."""
    def can_import():   # local: cloudpickle sends it by value, so a worker without the package can run it
        try:
            import importlib
            importlib.import_module("yade_scripts.study")
            return None
        except Exception as e:   # noqa: BLE001  any failure to import is the answer
            return f"{type(e).__name__}: {e}"
    bad = {w: err for w, err in client.run(can_import).items() if err}
    if bad:
        lines = [f"worker {w} cannot import the package ({err}); start it with `make worker ADDR=...`"
                 f" or PYTHONPATH={ROOT}" for w, err in bad.items()]
        raise WorkersNotReady("\n".join(lines))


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


def machine():
    """The CPU model and core count a time was measured on (times differ between machines of one kind)."""
    try:
        cpu = next((ln.split(":", 1)[1].strip() for ln in open("/proc/cpuinfo") if ln.startswith("model name")), "unknown")
    except OSError:
        cpu = "unknown"
    return f"{cpu}, {os.cpu_count()} cores"


def kind_of(case):
    """Cases of one kind cost alike per unit of plate travel: the test and the disk radius."""
    return case.get("test", "shear"), case.get("specimen", {}).get("radius")


def eta_s(finished, pending, workers):
    """Seconds left for the pending cases, shared by the workers: each costs what the finished ones
    of its kind (of any kind, where none) cost, scaled by plate velocity (steps go as 1 / velocity).
    finished: [(case, wall seconds)]. None before the first case has finished."""
    if not finished:
        return None

    def v(c):   # a case without a loading (a stub) counts as one of unit velocity
        return c.get("loading", {}).get("plate_velocity") or 1.0
    rate = {}   # kind -> wall seconds x plate velocity, the cost of a unit of travel
    for c, wall in finished:
        rate.setdefault(kind_of(c), []).append(wall * v(c))
    every = [r for rs in rate.values() for r in rs]
    cost = sum(sum(rate.get(kind_of(c), every)) / len(rate.get(kind_of(c), every)) / v(c) for c in pending)
    return cost / max(1, workers)


def eta_text(seconds):
    return "ETA -" if seconds is None else f"ETA {seconds / 60:.0f} min" if seconds >= 90 else f"ETA {seconds:.0f} s"


def longest_first(cases):
    """The cases in the order of their expected run time, longest first: finer disks first (more
    disks, smaller steps), a shear test before a tension test (which stops at its first crack
    band), a slower plate first (more steps to the same travel), a higher lateral stress first
    (a longer travel to its peak); a case without a radius last."""
    def cost(c):
        sp, load = c.get("specimen", {}), c.get("loading", {})
        return (-sp.get("radius", float("inf")), c.get("test") != "tension", -load.get("plate_velocity", float("inf")),
                sp.get("lateral_stress", 0.0))
    return sorted(cases, key=cost, reverse=True)


def sweep_command(cases, runs, workers, scheduler, label):
    """A command's sweep of `cases` in folder `runs`: 0 when every case finished, else the exit code
    once the error is printed (2: the folder is busy or unwritable, or no workers; 1: cases failed)."""
    try:
        runs.mkdir(parents=True, exist_ok=True)
        results, _ = run_sweep(cases, runs, int(workers), scheduler, label=label)
    except (FolderBusy, WorkersNotReady, OSError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    failed = [r["case_id"] for r in results if r["status"] == "failed"]
    if failed:
        print(f"{len(failed)} case(s) failed, see their log.txt under {runs}: {failed}", file=sys.stderr)
        return 1
    return 0


@contextlib.contextmanager
def cluster_client(workers, scheduler=None):
    """(cluster, client): a local cluster of `workers` single-threaded processes, or the running
    scheduler's (cluster None), its workers checked before any case; closed at the end."""
    from distributed import Client, LocalCluster
    cluster = None if scheduler else LocalCluster(n_workers=workers, threads_per_worker=1,
                                                  processes=True, dashboard_address=":0")   # any free port: no clash warning
    client = Client(scheduler or cluster)
    try:
        check_workers(client)
        yield cluster, client
    finally:
        client.close()
        if cluster:
            cluster.close()


_SHARED = {}   # while shared_sweeps runs: its cluster and client, and the folders whose locks it holds


@contextlib.contextmanager
def shared_sweeps(workers, scheduler=None):
    """One cluster for the sweeps that threads of this process run side by side (a validation's
    records: their cases differ, and while one record fits, another's cases keep the cores busy).
    Each folder's lock is taken at its first sweep and held to the end: another process is still
    refused it. Yields {runs, run_s: their summed wall time, workers}, counted as runs finish."""
    with contextlib.ExitStack() as stack:
        cluster, client = stack.enter_context(cluster_client(workers, scheduler))
        usage = {"runs": 0, "run_s": 0.0, "workers": workers}   # what ran: its cores' share of the wall time
        _SHARED.update(cluster=cluster, client=client, stack=stack, folders=set(), guard=threading.Lock(),
                       usage=usage, counted=set())
        try:
            yield usage
        finally:
            _SHARED.clear()


def run_sweep(cases, out, workers, scheduler=None, rerun=False, label="sweep", runner=run_case):
    """Run every case not finished yet on a Dask cluster; print progress; return (results, todo).

    A case whose worker dies is retried (retries=2) on another worker; the others are kept."""
    if _SHARED:
        folder = Path(out).resolve()
        with _SHARED["guard"]:
            if folder not in _SHARED["folders"]:
                _SHARED["stack"].enter_context(folder_lock(out / ".sweep.lock"))
                _SHARED["folders"].add(folder)
        return _run_sweep(cases, out, _SHARED["usage"]["workers"], None, rerun, label, runner, _SHARED)
    with folder_lock(out / ".sweep.lock"):   # no second sweep on this folder while this one runs
        return _run_sweep(cases, out, workers, scheduler, rerun, label, runner)


def _run_sweep(cases, out, workers, scheduler, rerun, label, runner, shared=None):
    todo = []
    for c in cases:
        f = out / c["case_id"]
        if rerun and case_done(f):
            move_aside(f)
        if not case_done(f):
            todo.append(c)
    t0 = time.time()
    if cases:   # a sweep whose cases were all shipped says nothing
        print(f"{label}: {len(cases)} cases, {len(todo)} to run ({len(cases) - len(todo)} finished before, reused)", flush=True)
    results = []
    if todo:
        from distributed import wait
        # a shared cluster is closed by shared_sweeps
        with contextlib.nullcontext((shared["cluster"], shared["client"])) if shared else \
                cluster_client(workers, scheduler) as (cluster, client):
            order = longest_first(todo)   # the last cases of a sweep are short ones: no core idles long at its end
            futs = [client.submit(runner, c, str(out / c["case_id"]), key=c["case_id"], retries=2, pure=False,
                                  priority=len(order) - i) for i, c in enumerate(order)]
            pending, n, announced = set(futs), 0, 0
            by_id, finished = {c["case_id"]: c for c in todo}, []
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
                        what = "ft" if info.get("test") == "tension" else "peak tau"
                        extra = f"{what} {info['peak_tau'] / 1e6:.3f} N/mm2, {info['wall_time_s']:.0f} s"
                        finished.append((by_id[r["case_id"]], info["wall_time_s"]))
                        if shared:
                            with shared["guard"]:
                                if r["case_id"] not in shared["counted"]:   # a case two sweeps share ran once
                                    shared["counted"].add(r["case_id"])
                                    shared["usage"]["runs"] += 1
                                    shared["usage"]["run_s"] += info["wall_time_s"]
                    eta = eta_text(eta_s(finished, [by_id[f.key] for f in pending], workers))
                    side = f"{label}: " if shared else ""   # sweeps side by side: say whose case this is
                    print(f"{side}[{n}/{len(todo)}] {r['status']:6s} {r['case_id']}  {extra}  ({time.time() - t0:.0f} s, {eta})",
                          flush=True)
                if not done:
                    for line in running_progress(out, [f.key for f in pending]):
                        print(line, flush=True)
                    print(f"{label}: {n}/{len(todo)} done, {time.time() - t0:.0f} s, "
                          f"{eta_text(eta_s(finished, [by_id[f.key] for f in pending], workers))}", flush=True)
                if cluster and pending and len(cluster.workers) < workers:
                    # the scheduler dropped a worker whose process stalled past the heartbeat limit (a machine
                    # suspended for minutes); the cluster does not start another by itself
                    lost = workers - len(cluster.workers)
                    if lost != announced:   # said once per loss, not on every pass while the new one starts
                        print(f"{label}: {lost} worker(s) lost; starting new ones", flush=True)
                    announced = lost
                    with shared["guard"] if shared else contextlib.nullcontext():   # one scale call at a time
                        cluster.scale(workers)
                elif cluster:
                    announced = 0
    return results, todo


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python3 -m yade_scripts.study", description=__doc__.splitlines()[0])
    ap.add_argument("study", help="study config, e.g. configs/study.json")
    ap.add_argument("--rerun", action="store_true", help="move finished cases aside and run them again")
    ap.add_argument("--scheduler", help="address of a running Dask scheduler (default: a local cluster)")
    ap.add_argument("--no-report", action="store_true")
    a = ap.parse_args(argv)
    try:
        study, cases = resolve_study(a.study)
    except ConfigError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    for note in study["notes"]:
        print(note)
    out = results_root() / study["name"]
    t0 = time.time()
    try:
        out.mkdir(parents=True, exist_ok=True)
        results, todo = run_sweep(cases, out, int(study["workers"]), a.scheduler or study.get("scheduler"),
                                  rerun=a.rerun, label=f"study '{study['name']}'")
        write_json(out / "study.json", {"study": study, "cases": [c["case_id"] for c in cases]})
    except (FolderBusy, WorkersNotReady, OSError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    failed = [r for r in results if r["status"] == "failed"]
    if todo:   # timing.json belongs to the run that computed the cases: a run that reused them all keeps it
        per_case = {}
        for c in cases:
            try:
                r = json.loads((out / c["case_id"] / "run.json").read_text())
                per_case[c["case_id"]] = {"steps": r["steps"], "wall_time_s": r["wall_time_s"]}
            except (OSError, KeyError, json.JSONDecodeError):
                per_case[c["case_id"]] = None
        done = [v for v in per_case.values() if v]
        write_json(out / "timing.json", {"wall_time_s": time.time() - t0, "cases_run": len(todo),
                                         "machine": machine(), "workers": int(study["workers"]),
                                         "steps_total": sum(v["steps"] for v in done),
                                         "case_wall_time_total_s": sum(v["wall_time_s"] for v in done),
                                         "cases": per_case})
    if not a.no_report:
        from postprocess import report
        report.build(study["name"])
    if failed:
        print(f"{len(failed)} case(s) failed: {[r['case_id'] for r in failed]} (see their log.txt or failed.json)",
              file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
