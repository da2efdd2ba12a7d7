"""Plate friction on one disk against Coulomb's closed form: held until the shear force its link
brings reaches mu_p N, then sliding with the plate's force at exactly mu_p N."""
import numpy as np
import pytest

from materials import params

plates = pytest.importorskip("yade_scripts.model.plates")
from yade_scripts.model.scene import Assembly  # noqa: E402
from yade import O, Vector3  # noqa: E402

LP = params.link_params(params.paper_set("0.6", "test"), 0.0025, 0.1)
MU_P = 0.3


def test_disk_on_plate_sticks_then_slides_at_mu_N():
    # disk 0 bears on a plate below it; disk 1, above, is driven: pressed down, then moved sideways
    a = Assembly(np.array([[0.0, 0.0], [0.0, LP.L0]]), LP.L0 / 2, LP, link_setup=lambda links: {"strength": [1e6]})
    O.bodies[1].state.blockedDOFs = "xyzXYZ"
    plate = plates.PlateFriction([0], -1, MU_P)
    a.law.boundary.append(plate.step)
    press = 0.2 * LP.C / LP.kn
    O.bodies[1].state.vel = Vector3(0, -press / (50 * O.dt), 0)
    O.run(50, True)
    O.bodies[1].state.vel = Vector3(0, 0, 0)
    N = LP.kn * press                       # the link's compression, borne by the plate
    slip_at = MU_P * N / LP.ks              # closed form: the link's shear reaches mu_p N
    v = slip_at / (200 * O.dt)
    O.bodies[1].state.vel = Vector3(v, 0, 0)
    x0, rows = O.bodies[0].state.pos[0], []
    for _ in range(600):
        O.step()
        rows.append((O.bodies[1].state.pos[0] - O.bodies[0].state.pos[0], O.bodies[0].state.pos[0] - x0,
                     plate.force[0], O.forces.f(0)[1], O.bodies[0].state.vel[0]))
    rel, moved, fx, fy, vx = np.array(rows).T
    held = rel < 0.95 * slip_at
    assert held.sum() > 100 and np.all(np.abs(moved[held]) < 1e-12)      # stuck: the plate holds the disk
    moving = np.abs(vx) > 1e-9 * v               # a held disk keeps a round-off speed (~1e-19 m/s)
    sliding = moving & np.roll(moving, 1)          # moving into and out of this step: the plate could not hold it
    sliding[0] = False
    assert sliding.sum() > 100
    assert rel[np.flatnonzero(moving)[0]] == pytest.approx(slip_at, rel=0.01)   # it lets go where Coulomb says
    # while sliding the plate pulls back with mu_p times the push on it (the normal force now, per step)
    assert np.allclose(np.abs(fx[sliding]), MU_P * np.abs(fy[sliding]), rtol=1e-9)
    assert np.abs(fy[sliding]).mean() == pytest.approx(N, rel=1e-3)
