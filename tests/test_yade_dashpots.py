"""The links' Voigt-Kelvin dashpots (yade_scripts/model/dashpots.py) on one link of two free
disks: the relative motion is a damped oscillator of the reduced mass, whose decay rate zeta
omega_n and frequency omega_n sqrt(1 - zeta^2) are closed forms; and the work the dashpots report
is the energy the oscillator lost."""
import numpy as np
import pytest

from materials import params

scene = pytest.importorskip("yade_scripts.model.scene")
from yade import O, Vector3  # noqa: E402

LP = params.link_params(params.paper_set("0.6", "test"), 0.0025, 0.1)
DT_FRACTION = 0.002   # of the pair's period: the explicit steps' own errors, O(omega dt), are ~1e-3 here


def oscillate(ratio, direction, periods=3.0):
    """Two free disks on one link, given opposite velocities along the link (direction 'normal')
    or across it ('shear', spins blocked), run for `periods` undamped periods. -> (times,
    relative displacement along the direction, the dashpots' work, the kinetic and spring energies
    at the start and the end)."""
    a = scene.Assembly(np.array([[0.0, 0.0], [LP.L0, 0.0]]), LP.L0 / 2.0, LP, interaction_range=1.2,
                       dashpot_ratio=ratio)
    k = LP.kn if direction == "normal" else LP.ks
    m = O.bodies[0].state.mass
    omega = np.sqrt(k / (m / 2.0))
    O.dt = DT_FRACTION * 2 * np.pi / omega
    axis = 0 if direction == "normal" else 1
    for b in O.bodies:
        b.state.blockedDOFs = "xzXYZ" if direction == "shear" else "yzXYZ"
    v0 = 0.1 * LP.T / np.sqrt(k * m)   # a force amplitude below a tenth of any strength: elastic
    for b, s in zip(O.bodies, (-1.0, 1.0)):
        v = [0.0, 0.0, 0.0]
        v[axis] = 0.5 * s * v0
        b.state.vel = Vector3(*v)
    start = 0.25 * m * v0 ** 2   # kinetic, two disks at v0 / 2
    t, u = [], []
    for _ in range(int(periods * 2 * np.pi / omega / O.dt)):
        O.step()
        t.append(O.time)
        u.append(O.bodies[1].state.pos[axis] - O.bodies[0].state.pos[axis] - (LP.L0 if axis == 0 else 0.0))
    t, u = np.array(t), np.array(u)
    vel = [O.bodies[i].state.vel[axis] for i in (0, 1)]
    end = 0.5 * m * (vel[0] ** 2 + vel[1] ** 2) + 0.5 * k * u[-1] ** 2
    return t, u, a.dashpots, omega, start, end, a.law.state[0]


def peaks(t, u):
    """Times and heights of the local maxima of u, each refined by a parabola through three samples."""
    j = np.flatnonzero((u[1:-1] > u[:-2]) & (u[1:-1] >= u[2:])) + 1
    dt = t[1] - t[0]
    c = 0.5 * (u[j - 1] - u[j + 1]) / (u[j - 1] - 2 * u[j] + u[j + 1])
    return t[j] + c * dt, u[j] - 0.25 * (u[j - 1] - u[j + 1]) * c


def swings(t, u):
    """Each maximum's time and its height over the next minimum: a decay read from these does not
    depend on where the oscillation is centred (the shear spring's rest need not be u = 0)."""
    tp, up = peaks(t, u)
    tn, un = peaks(t, -u)
    nxt = np.searchsorted(tn, tp)
    keep = nxt < len(tn)
    return tp[keep], up[keep] + un[nxt[keep]]


@pytest.mark.yade
@pytest.mark.parametrize("direction", ["normal", "shear"])
@pytest.mark.parametrize("ratio", [0.05, 0.2])
def test_one_link_is_a_damped_oscillator_of_the_closed_form(ratio, direction):
    t, u, dashpots, omega, start, end, state = oscillate(ratio, direction)
    tp, up = swings(t, u)
    assert len(tp) >= 2 and state == 0   # elastic throughout
    period = np.mean(np.diff(tp))
    decay = np.mean(np.log(up[:-1] / up[1:])) / period
    assert 2 * np.pi / period == pytest.approx(omega * np.sqrt(1 - ratio ** 2), rel=0.01)
    assert decay == pytest.approx(ratio * omega, rel=0.01)
    # what the oscillator lost is what the dashpots report they dissipated
    assert start - end == pytest.approx(dashpots.dissipated, rel=0.01)


@pytest.mark.yade
def test_without_dashpots_the_oscillator_keeps_its_energy():
    t, u, dashpots, omega, start, end, _ = oscillate(0.0, "normal")
    assert dashpots is None
    tp, up = swings(t, u)
    assert up[-1] == pytest.approx(up[0], rel=1e-3) and end == pytest.approx(start, rel=1e-3)


@pytest.mark.yade
def test_with_spinning_disks_the_dashpots_work_is_the_energy_lost():
    """Across the link with the spins free, the shear dashpot's forces and torques on both disks:
    kinetic (both translation and spin) plus spring energy lost equals the work they report."""
    ratio = 0.2
    a = scene.Assembly(np.array([[0.0, 0.0], [LP.L0, 0.0]]), LP.L0 / 2.0, LP, interaction_range=1.2,
                       dashpot_ratio=ratio)
    m, inertia = O.bodies[0].state.mass, O.bodies[0].state.inertia[2]
    O.dt = DT_FRACTION * 2 * np.pi / np.sqrt(2 * LP.ks / m)
    for b, s in zip(O.bodies, (-1.0, 1.0)):
        b.state.blockedDOFs = "zXY"
        b.state.vel = Vector3(0.0, 0.05 * s * LP.T / np.sqrt(LP.ks * m), 0.0)

    def energy():
        i = O.interactions[0, 1]
        springs = i.phys.normalForce.squaredNorm() / (2 * LP.kn) + i.phys.shearForce.squaredNorm() / (2 * LP.ks)
        return springs + sum(0.5 * m * b.state.vel.squaredNorm() + 0.5 * inertia * b.state.angVel[2] ** 2
                             for b in O.bodies)
    O.step()
    start, done = energy(), a.dashpots.dissipated
    O.run(2000, True)
    assert start - energy() == pytest.approx(a.dashpots.dissipated - done, rel=0.01)
    # a quarter of it gone (the rolling mode, no slip at the contact, keeps the rest): not a trifle
    assert a.dashpots.dissipated - done > 0.25 * start
