"""Benchmark: ms per step of the Table 1 composition against plain JCFpm on the same specimen.

Blocks of steps alternate between the two engine lists in one process (the machines are noisy),
and the median of each is reported. Writes results/bench/law.json."""
import json
import statistics
import sys
import time
from pathlib import Path

from materials import params
from postprocess.results_io import RESULTS, write_json
from yade_scripts import yadeenv
from yade_scripts.cases import _read
from yade_scripts.shear_test import ShearTest

yade = yadeenv.load()
from yade import O  # noqa: E402


def measure(n_disks, cfg):
    spec = _read("configs/specimen.json", "bench")
    spec["radius"] = spec["radius"] * (2686 / n_disks) ** 0.5   # 2686 disks at the default radius
    spec["bar_rows"] = []
    loading = _read("configs/loading.json", "bench")
    case = {"case_id": f"bench-{n_disks}", "specimen": spec, "loading": loading,
            "material": params.material_set(cfg["material_set"]).to_dict()}
    out = RESULTS / "bench" / f"work-{n_disks}"
    out.mkdir(parents=True, exist_ok=True)
    import os
    os.chdir(out)
    st = ShearTest(case, out)
    st.build()
    st.start_loading()
    O.run(cfg["preload_steps"], True)   # load the specimen so the law has work to do
    full = list(O.engines)
    plain = [e for e in full if not e.label.startswith("table1")]
    t1, t0 = [], []
    for _ in range(cfg["blocks"]):
        for engines, acc in ((full, t1), (plain, t0)):
            O.engines = engines
            s = time.perf_counter()
            O.run(cfg["steps_per_block"], True)
            acc.append((time.perf_counter() - s) / cfg["steps_per_block"] * 1e3)
    O.engines = full
    m1, m0 = statistics.median(t1), statistics.median(t0)
    r = {"disks": len(st.geo.xy), "links": len(st.a.links), "ms_per_step_table1": m1, "ms_per_step_plain": m0,
         "ratio": m1 / m0, "blocks_table1": t1, "blocks_plain": t0}
    print(f"bench-law {r['disks']:6d} disks: table1 {m1:.3f} ms/step, plain JCFpm {m0:.3f} ms/step, "
          f"ratio {r['ratio']:.3f}", flush=True)
    return r


def main(argv=None):
    argv = sys.argv[1:] if argv is None else argv
    cfg = json.loads(Path(argv[0] if argv else "configs/bench-law.json").read_text())
    runs = [measure(n, cfg) for n in cfg["disks"]]
    ref = min(runs, key=lambda r: abs(r["disks"] - cfg["reference_disks"]))
    out = {**{k: ref[k] for k in ("disks", "ms_per_step_table1", "ms_per_step_plain", "ratio")},
           "sizes": runs, "yade_threads": O.numThreads}
    write_json(RESULTS / "bench" / "law.json", out)
    print(f"wrote {RESULTS / 'bench' / 'law.json'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
