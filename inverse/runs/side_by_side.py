"""Independent jobs of one validation (its records' truths, its records' pipelines) run side by side
in threads, their sweeps on one shared cluster (yade_scripts.study.shared_sweeps): each record's
runs come in small batches with fitting between, which alone leaves cores idle."""
from concurrent.futures import ThreadPoolExecutor


def side_by_side(fn, items):
    """[fn(item)] in the items' order, every job run to its end; then the first error, if any, is
    raised (what the others computed is on disk, reused by hash on a rerun)."""
    if not items:
        return []
    with ThreadPoolExecutor(max_workers=len(items)) as pool:
        futures = [pool.submit(fn, item) for item in items]
        errors = [f.exception() for f in futures]   # waits for each
    first = next((e for e in errors if e is not None), None)
    if first is not None:
        raise first
    return [f.result() for f in futures]
