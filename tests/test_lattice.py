"""Closed-form hexagonal lattice elasticity and the link mapping (no YADE)."""
import math

import pytest

from materials import lattice, params
from materials.errors import ConfigError


@pytest.mark.parametrize("nu", [-0.5, 0.0, 0.15, 0.3])
def test_stiffness_mapping_inverts(nu):
    kn, ks = lattice.link_stiffness(25.5e9, nu, 0.1)
    E, nu2 = lattice.lattice_moduli(kn, ks, 0.1)
    assert E == pytest.approx(25.5e9, rel=1e-12) and nu2 == pytest.approx(nu, abs=1e-12)


def test_central_force_lattice():
    # ks = 0: the triangular spring network has nu = 1/3 and E t = 2 kn / sqrt(3)
    E, nu = lattice.lattice_moduli(1.0, 0.0, 1.0)
    assert nu == pytest.approx(1 / 3) and E == pytest.approx(2 / math.sqrt(3))


def test_link_params_units_and_L_ut():
    m = params.paper_set("0.6", "test")
    lp = params.link_params(m, 0.0025, 0.1)
    assert lp.T == pytest.approx(2.65e6 * 0.005 * 0.1 / math.sqrt(3))
    assert lp.L_ut == pytest.approx(0.005 * (1 + 400e-6))
    assert lp.L_ut > lp.L0 + lp.T / lp.kn


def test_L_ut_inside_cutoff_rejected():
    m = params.paper_set("0.6", "test")
    bad = params.MaterialSet(**{**m.to_dict(), "tensile_strain": 1e-5})
    with pytest.raises(ConfigError, match="L_ut"):
        params.link_params(bad, 0.0025, 0.1)


def test_disordered_lattice_keeps_disks_apart_and_reduces_to_hex():
    import numpy as np
    from scipy.spatial.distance import pdist, squareform
    from yade_scripts.geometry import disordered_lattice, hex_lattice, near_pairs
    R = 1.0
    xy0, r0 = disordered_lattice(30.0, 30.0, R, 0.0, np.random.default_rng(3))
    assert np.array_equal(xy0, hex_lattice(30.0, 30.0, R)) and np.all(r0 == R)
    xy, r = disordered_lattice(30.0, 30.0, R, 0.1, np.random.default_rng(3))
    d = squareform(pdist(xy))
    gap = d - (r[:, None] + r[None, :])
    np.fill_diagonal(gap, np.inf)
    assert gap.min() >= -1e-12                      # no overlaps
    assert r.min() >= 0.8 * R - 1e-12 and r.max() <= 0.9 * R + 1e-12
    nominal = np.full(len(xy), R)                   # pore links between lattice neighbours only
    assert len(near_pairs(xy, nominal, 1.2)) == len(near_pairs(xy0, nominal, 1.2))


def test_lattice_eigenfrequency_bounds_an_assembled_block():
    import numpy as np
    """The Bloch bound against the largest eigenvalue of a block's stiffness matrix assembled
    spring by spring (free edges): never below it, and within a few % for a 14 x 14 block."""
    from materials import lattice, params
    from yade_scripts.geometry import hex_lattice, near_pairs
    lp = params.link_params(params.paper_set("0.6", "test"), 0.0025, 0.1)
    R = lp.L0 / 2
    xy = hex_lattice(28 * R, 25 * R, R)
    pairs = near_pairs(xy, np.full(len(xy), R), 1.2)
    n = len(xy)
    K = np.zeros((3 * n, 3 * n))
    for a, b in pairs:
        d = (xy[b] - xy[a]) / np.linalg.norm(xy[b] - xy[a])
        t = np.array([-d[1], d[0]])
        B = np.zeros((2, 3 * n))
        B[0, 3 * a:3 * a + 2], B[0, 3 * b:3 * b + 2] = -d, d
        B[1, 3 * a:3 * a + 2], B[1, 3 * b:3 * b + 2] = -t, t
        B[1, 3 * a + 2] = B[1, 3 * b + 2] = -R
        K += B.T @ np.diag([lp.kn, lp.ks]) @ B
    m = np.tile([lp.disk_mass, lp.disk_mass, lp.disk_inertia], n)
    block = np.linalg.eigvalsh(K / np.sqrt(np.outer(m, m))).max()
    bound = lattice.max_frequency_squared(lp.kn, lp.ks, R, lp.disk_mass, lp.disk_inertia)
    assert block <= bound * (1 + 1e-9)
    assert block >= 0.95 * bound
