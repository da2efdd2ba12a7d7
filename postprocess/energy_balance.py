"""The energy balance's numbers and page (pure Python): the terms of a run's energy.csv, the
summary of its last row, the table and the figure (yade_scripts/energy_balance.py runs the cases)."""
import csv
import math

TERMS = ["work_plate", "work_edges", "kinetic", "elastic", "damping", "dashpots", "friction", "cracks", "steel"]
LABELS = {"kinetic": "kinetic", "elastic": "elastic (springs, bars)", "damping": "global damping",
          "dashpots": "link dashpots", "friction": "friction", "cracks": "cracks", "steel": "bars' plastic flow"}


def summary(rows):
    """The last row's terms, each as a share of the work in, and the residual."""
    last = rows[-1]
    work = last["work_plate"] + last["work_edges"]
    return {"step": last["step"], "work_in_J": work, "residual": last["residual"],
            "shares": {k: last[k] / work for k in TERMS[2:]}, "terms_J": {k: last[k] for k in TERMS},
            "largest_residual_after_first_tenth": max((abs(r["residual"]) for r in rows[len(rows) // 10:]
                                                       if math.isfinite(r["residual"])), default=math.nan)}


def read_rows(path):
    with open(path) as f:
        return [{k: float(v) for k, v in r.items()} for r in csv.DictReader(f)]


def markdown(summary):
    tol = summary["tolerance"]
    lines = [f"Work in against what the specimen holds and lost, from the start of loading to the end of the run "
             f"({summary['material_set']}, seed {summary['seed']}, disks of {summary['radius_mm']:g} mm radius); "
             f"the balance closes when |residual| <= {tol:.0%} of the work in.", "",
             "| variant | work in (J) | " + " | ".join(LABELS[k] for k in TERMS[2:]) + " | residual | largest residual after the first tenth | closes |",
             "|---" * (len(TERMS) + 3) + "|"]
    for name, v in summary["variants"].items():
        shares = " | ".join(f"{v['shares'][k]:.1%}" for k in TERMS[2:])
        lines.append(f"| {name} | {v['work_in_J']:.3f} | {shares} | {v['residual']:+.2%} | "
                     f"{v['largest_residual_after_first_tenth']:.2%} | {'yes' if v['closes'] else 'no'} |")
    lines += ["", "Each term is read on its own (yade_scripts/model/energy.py): the plate's push times its velocity and "
              "the edge forces times their disks' travel; the kinetic and elastic energy from the bodies and springs; "
              "global damping from YADE's tally; the dashpots' work from their pass; friction as the plastic work of "
              "each sliding contact; cracks as what each link held when it broke and what bridging cracks lose as they "
              "soften; the bars' yield work and the energy a bar held when it broke."]
    return "\n".join(lines) + "\n"


def figure(rows_by_variant, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(1, len(rows_by_variant), figsize=(6.5 * len(rows_by_variant), 4.5), squeeze=False)
    for ax, (name, rows) in zip(axes[0], rows_by_variant.items()):
        x = [r["plate_travel"] * 1e3 for r in rows]
        ax.stackplot(x, *[[r[k] for r in rows] for k in TERMS[2:]], labels=[LABELS[k] for k in TERMS[2:]], alpha=0.8)
        ax.plot(x, [r["work_plate"] + r["work_edges"] for r in rows], "k-", lw=2, label="work in")
        ax.set(title=name, xlabel="plate travel (mm)", ylabel="energy since loading began (J)")
    axes[0][-1].legend(loc="upper left", fontsize=8)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
