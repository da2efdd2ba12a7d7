"""The time step against the integrator: a free block with random velocities keeps its energy at
0.95 of the critical step and blows up at 1.2 (the bound is the lattice's exact largest
eigenfrequency, not a loose one)."""
import numpy as np
import pytest

from materials import params

scene = pytest.importorskip("yade_scripts.model.scene")
from yade import O, Vector3, utils  # noqa: E402
from yade_scripts.geometry import hex_lattice  # noqa: E402

LP = params.link_params(params.paper_set("0.6", "test"), 0.0025, 0.1)


def energy_growth(factor, steps=3000):
    R = LP.L0 / 2
    a = scene.Assembly(hex_lattice(24 * R, 21 * R, R), R, LP, link_setup=lambda links: {"strength": [1e6] * len(links)},
                       sweep_interval=10 ** 6)
    rng = np.random.default_rng(0)
    for b in O.bodies:
        b.state.vel = Vector3(*(1e-4 * rng.standard_normal(2)), 0)
        b.state.angVel = Vector3(0, 0, 1e-4 / R * rng.standard_normal())
    O.dt = factor * a.dt_crit
    def total():
        e = utils.kineticEnergy()
        for i in O.interactions:
            p = i.phys
            e += 0.5 * (p.normalForce.squaredNorm() / p.kn + p.shearForce.squaredNorm() / p.ks)
        return e
    O.run(10, True)
    e0 = total()
    O.run(steps, True)
    return total() / e0


def test_stable_just_below_the_critical_step_unstable_above():
    assert energy_growth(0.95) < 1.5
    assert energy_growth(1.2) > 1e3


def test_yade_runs_one_thread_unless_asked():
    """JCFpm writes its crack records from every thread into one unlocked file (a burst of breaks in
    one step garbled it and the law could not read it): YADE runs one thread unless asked."""
    import os
    import subprocess
    from pathlib import Path
    root = Path(__file__).resolve().parent.parent
    # the package first (as `python3 -m yade_scripts.model.<command>` does), then what could load OpenMP
    code = ("import yade_scripts.model, numpy, scipy.spatial, pandas, matplotlib; from yade_scripts.model import yadeenv; "
            "yadeenv.load(); from yade import O; print('threads', O.numThreads)")
    for env_threads, want in ((None, 1), ("2", 2)):
        env = {k: v for k, v in os.environ.items() if k != "OMP_NUM_THREADS"}
        env["PYTHONPATH"] = str(root)
        if env_threads:
            env["OMP_NUM_THREADS"] = env_threads
        out = subprocess.run(["/usr/bin/python3", "-c", code], env=env, capture_output=True, text=True, timeout=120).stdout
        assert f"threads {want}" in out, out
