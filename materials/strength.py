"""Empirical strength relations of the paper (Section 3, Eqs. 1-4) as functions of f'c.

Units: the coefficients of Eqs. 1-3 are those of the kgf/cm2 system (Japanese practice of the
paper's sources; with f'c in N/mm2 Eq. 1 would give 0.13 f'c instead of the "less than 0.1 f'c"
the paper states). So each function takes and returns N/mm2 and converts internally.
Eq. 4 is homogeneous of degree one, so it holds in any stress unit.

CLI: /usr/bin/python3 -m materials.strength FC   (FC in N/mm2) -> one JSON object.
"""
import json
import math
import sys

from materials.errors import ConfigError

G0 = 9.80665                    # standard gravity, m/s2 (definition of the kgf)
KGF_CM2_PER_N_MM2 = 100.0 / G0  # 1 N/mm2 = 10.197 kgf/cm2
FC_MAX = 200.0                  # N/mm2: beyond ultra-high-performance concrete, where Eqs. 1-4 were never fitted


def _check_fc(fc, source="f'c"):
    if isinstance(fc, bool) or not isinstance(fc, (int, float)) or not 0 < fc <= FC_MAX:
        raise ConfigError(source, "fc", f"a compressive strength in (0, {FC_MAX:g}] N/mm2", fc)


def ft_direct_tension(fc):
    """Eq. 1: ft = 0.22 f'c^0.84 (kgf/cm2); direct tension, the one the paper uses."""
    _check_fc(fc)
    return 0.22 * (fc * KGF_CM2_PER_N_MM2) ** 0.84 / KGF_CM2_PER_N_MM2


def ft_splitting(fc):
    """Eq. 2: ft = 1.73 sqrt(f'c) (kgf/cm2); splitting test."""
    _check_fc(fc)
    return 1.73 * math.sqrt(fc * KGF_CM2_PER_N_MM2) / KGF_CM2_PER_N_MM2


def ft_rupture(fc):
    """Eq. 3: ft = 3 sqrt(f'c) (kgf/cm2); modulus of rupture, three-point bending."""
    _check_fc(fc)
    return 3.0 * math.sqrt(fc * KGF_CM2_PER_N_MM2) / KGF_CM2_PER_N_MM2


def cohesion(ft, fc):
    """Eq. 4: c = 0.5 sqrt(ft f'c), any consistent stress unit."""
    _check_fc(fc)
    if isinstance(ft, bool) or not isinstance(ft, (int, float)) or not ft > 0:
        raise ConfigError("ft", "ft", "a tensile strength > 0 N/mm2", ft)
    return 0.5 * math.sqrt(ft * fc)


def strengths(fc):
    """All of Eqs. 1-4 for one f'c (N/mm2); the cohesion uses the direct-tension ft (Eq. 1)."""
    ft1 = ft_direct_tension(fc)
    return {"fc": float(fc), "ft_eq1": ft1, "ft_eq2": ft_splitting(fc), "ft_eq3": ft_rupture(fc),
            "cohesion_eq4": cohesion(ft1, fc)}


def main(argv=None):
    import argparse
    ap = argparse.ArgumentParser(prog="python3 -m materials.strength",
                                 description="Eqs. 1-4 of the paper for one compressive strength, as one JSON object.")
    ap.add_argument("fc", metavar="FC", help="compressive strength f'c in N/mm2 (> 0)")
    args = ap.parse_args(argv)
    try:
        fc = float(args.fc)
    except ValueError:
        fc = None
    try:
        if fc is None or not 0 < fc <= FC_MAX:
            raise ConfigError("command line", "FC", f"a number in (0, {FC_MAX:g}] (N/mm2)", args.fc)
        print(json.dumps(strengths(fc)))
    except ConfigError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
