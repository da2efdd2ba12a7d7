"""Closed-form elasticity of a regular triangular (hexagonal) lattice of touching disks.

Each link has a normal spring kn and a tangential spring ks. For affine strain of the lattice
(which is exact here: every node is a centre of symmetry, so disks do not rotate relative to the
lattice), the strain energy gives the 2D Lame constants (force per length)

    lambda = sqrt(3) (kn - ks) / 4,   mu = sqrt(3) (kn + ks) / 4,

hence, in plane stress for thickness t,

    E  = 2 sqrt(3) kn (kn + ks) / ((3 kn + ks) t),   nu = (kn - ks) / (3 kn + ks).

Source: the standard result for spring lattices, e.g. Griffiths & Mustoe, Int. J. Numer. Meth.
Eng. 50 (2001) 1759-1775, and Wang & Mora, J. Mech. Phys. Solids 56 (2008) (ks = 0 gives the
central-force value nu = 1/3). Derivation in docs: sum over the three link directions of
n_i n_j n_k n_l = 3/8 (d_ij d_kl + d_ik d_jl + d_il d_jk).

Link area: the Voronoi edge between two neighbours of the lattice has length L0 / sqrt(3); under
a uniform stress sigma a link then carries sigma * L0 t / sqrt(3) (hydrostatic case, exact). We use
A = (R1 + R2) t / sqrt(3), which equals that for touching disks.
"""
import math

NU_MAX = 1.0 / 3.0   # ks >= 0 requires nu <= 1/3
NU_MIN = -1.0


def stiffness_ratio(nu):
    """ks / kn that gives Poisson's ratio nu: r = (1 - 3 nu) / (1 + nu)."""
    return (1.0 - 3.0 * nu) / (1.0 + nu)


def link_stiffness(E, nu, t):
    """(kn, ks) in N/m for Young's modulus E (Pa), Poisson's ratio nu, thickness t (m)."""
    r = stiffness_ratio(nu)
    kn = E * t * (3.0 + r) / (2.0 * math.sqrt(3.0) * (1.0 + r))
    return kn, r * kn


def lattice_moduli(kn, ks, t):
    """(E, nu) of the lattice in plane stress: the inverse of link_stiffness."""
    E = 2.0 * math.sqrt(3.0) * kn * (kn + ks) / ((3.0 * kn + ks) * t)
    nu = (kn - ks) / (3.0 * kn + ks)
    return E, nu


def link_area(r1, r2, t):
    """Cross-section (m2) that turns a link stress into a link force: width (R1+R2)/sqrt(3) times t."""
    return (r1 + r2) * t / math.sqrt(3.0)


def hashin_shtrikman_2d(E1, E2, nu, f2):
    """(lower, upper) bounds of the Young's modulus (plane stress) of an isotropic two-phase 2D
    composite, both phases with Poisson's ratio nu, phase 2 (moduli E2) at area fraction f2.

    The 2D bounds (Hashin 1965, transverse moduli of fibre composites) on the area bulk modulus
    k = E / (2 (1 - nu)) and the shear modulus m = E / (2 (1 + nu)); E = 4 k m / (k + m) rises
    with both, so it inherits their bounds."""
    def moduli(E):
        return E / (2.0 * (1.0 - nu)), E / (2.0 * (1.0 + nu))

    def bound(Ea, Eb, fb):   # phase a as the reference: the lower bound when a is the softer
        ka, ma = moduli(Ea)
        kb, mb = moduli(Eb)
        fa = 1.0 - fb
        k = ka + fb / (1.0 / (kb - ka) + fa / (ka + ma)) if kb != ka else ka
        m = ma + fb / (1.0 / (mb - ma) + fa * (ka + 2 * ma) / (2 * ma * (ka + ma))) if mb != ma else ma
        return 4 * k * m / (k + m)
    soft, stiff = (E1, E2) if E1 <= E2 else (E2, E1)
    f_stiff = f2 if E2 >= E1 else 1.0 - f2
    return bound(soft, stiff, f_stiff), bound(stiff, soft, 1.0 - f_stiff)


def max_frequency_squared(kn, ks, radius, mass, inertia, k_points=61):
    """Largest omega^2 (1/s2) of the infinite regular triangular lattice of touching disks with
    in-plane translation and rotation: the largest eigenvalue of M^-1/2 D(k) M^-1/2 over the
    wave vectors k of a grid covering the Brillouin zone, D(k) the Bloch dynamical matrix of the
    normal (kn) and shear (ks, lever R on both disks) springs. A finite block with free or held
    edges has fewer springs, so its largest eigenvalue is not above this one."""
    import numpy as np
    a = 2.0 * radius
    dirs = [np.array([np.cos(t), np.sin(t)]) for t in np.radians([0.0, 60.0, 120.0])]   # one link per direction and cell
    m_half = np.diag(1.0 / np.sqrt([mass, mass, inertia]))
    K = np.diag([kn, ks])
    best = 0.0
    for kx in np.linspace(-np.pi / a, np.pi / a, k_points) * 2:
        for ky in np.linspace(-np.pi / a, np.pi / a, k_points) * 2:
            D = np.zeros((3, 3), complex)
            for n in dirs:
                t = np.array([-n[1], n[0]])
                phase = np.exp(1j * (kx * n[0] + ky * n[1]) * a)
                # (normal, shear) opening of the link to the neighbour along n: u2 - u1 and -R (th1 + th2)
                B = (np.array([[n[0], n[1], 0.0], [t[0], t[1], -radius]]) * phase
                     - np.array([[n[0], n[1], 0.0], [t[0], t[1], radius]]))
                D += B.conj().T @ K @ B
            best = max(best, float(np.linalg.eigvalsh(m_half @ D @ m_half).max()))
    return best
