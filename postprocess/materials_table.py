"""Table 2 reproduced: for each entry the paper's value, the value we compute or use, the difference.

Writes results/materials/table2.csv and table2.md. Run: /usr/bin/python3 -m postprocess.materials_table
"""
import sys

import pandas as pd

from materials import params, strength
from postprocess.results_io import results_root, write_atomic



def table2_rows():
    facts = params.paper_facts()["concrete"]
    rows = []
    for wc in params.WC_VALUES:
        c = facts[wc]
        eqs = strength.strengths(c["fc"]["value"])
        test = params.paper_set(wc, "test")
        computed = {  # entry: (paper key, our value, how we got it)
            "E (N/mm2)": ("E", test.E, "Table 2 as used (x1e4)"),
            "nu": ("nu", test.nu, "Table 2 as used"),
            "cohesion test (N/mm2)": ("cohesion_test", test.cohesion, "Table 2 as used"),
            "cohesion Eq. 4 (N/mm2)": ("cohesion_eq", eqs["cohesion_eq4"], "Eq. 4 with ft of Eq. 1"),
            "friction coefficient": ("friction", test.friction, "Table 2 as used"),
            "ft test (N/mm2)": ("ft_test", test.ft, "Table 2 as used"),
            "ft Eq. 1 (N/mm2)": ("ft_eq", eqs["ft_eq1"], "Eq. 1 from f'c"),
            "tensile strain (1e-6)": ("tensile_strain", test.tensile_strain * 1e6, "Table 2 as used"),
        }
        for entry, (key, ours, how) in computed.items():
            paper = c[key]["value"] * (1e4 if key == "E" else 1.0)
            rows.append({"wc": wc, "entry": entry, "paper": paper, "computed": ours,
                         "difference": ours - paper, "difference_pct": 100.0 * (ours - paper) / paper,
                         "how": how, "source": c[key]["source"]})
        for name, ratio_of in (("ft Eq. 2 / f'c", "ft_eq2"), ("ft Eq. 3 / f'c", "ft_eq3"), ("ft Eq. 1 / f'c", "ft_eq1")):
            rows.append({"wc": wc, "entry": name, "paper": float("nan"), "computed": eqs[ratio_of] / eqs["fc"],
                         "difference": float("nan"), "difference_pct": float("nan"),
                         "how": "ratio, to compare with the ranges of Section 3", "source": "Section 3"})
    return pd.DataFrame(rows)


def to_markdown(df):
    lines = ["| w/c | entry | paper | computed | difference | diff % | how |", "|---|---|---|---|---|---|---|"]
    fmt = lambda v: "" if v != v else f"{v:.4g}"
    for r in df.itertuples():
        lines.append(f"| {r.wc} | {r.entry} | {fmt(r.paper)} | {fmt(r.computed)} | {fmt(r.difference)} | "
                     f"{fmt(r.difference_pct)} | {r.how} |")
    return "\n".join(lines) + "\n"


def main(argv=None):
    import argparse
    argparse.ArgumentParser(prog="python3 -m postprocess.materials_table",
                            description="Write results/materials/table2.{csv,md}: Table 2, paper against computed.").parse_args(argv)
    df = table2_rows()
    out = results_root() / "materials"
    write_atomic(out / "table2.csv", df.to_csv(index=False))
    write_atomic(out / "table2.md", "# Table 2, paper against computed\n\n" + to_markdown(df))
    print(f"wrote {out / 'table2.csv'} and table2.md ({len(df)} rows)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
