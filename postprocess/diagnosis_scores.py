"""Scores of a blind validation from its answer key and the diagnosis' verdicts (pure numpy)."""
import numpy as np


def score(key, verdicts):
    lib_cases = [k for k in key if k["kind"] == "library"]
    hits = [k for k in lib_cases if verdicts[k["name"]]["effect"] == k["effect"]]
    mag_err = [abs(verdicts[k["name"]]["magnitude"] - k["magnitude"]) / k["magnitude"] for k in hits]
    shrinks = {m: [verdicts[k["name"]][m] for k in lib_cases if m in verdicts[k["name"]]]
               for m in ("shrink", "shrink_squared", "shrink_raw")}
    false = lambda kind: sum(1 for k in key if k["kind"] == kind and verdicts[k["name"]]["verdict"] == "attributed")  # noqa: E731
    return {"cases": len(key), "library_cases": len(lib_cases),
            "null_cases": sum(1 for k in key if k["kind"] == "null"),
            "out_of_library_cases": sum(1 for k in key if k["kind"] == "out_of_library"),
            "top1_accuracy": len(hits) / len(lib_cases) if lib_cases else float("nan"),
            "magnitude_rel_error_median": float(np.median(mag_err)) if mag_err else float("nan"),
            "null_false_attributions": false("null"),
            "out_of_library_false_attributions": false("out_of_library"),
            **{f"median_{m}": float(np.median(v)) if v else float("nan") for m, v in shrinks.items()}}


def scores_markdown(s):
    lines = [f"# Blind validation, SEED={s['seed']} ({s['cases']} cases, {s['specimen']['radius_mm']:g} mm disks, "
             f"{s['wall_time_s'] / 60:.1f} min)", "",
             "| score | value | target |", "|---|---|---|",
             f"| top-1 accuracy (library cases) | {s['top1_accuracy']:.2f} | >= 0.8 |",
             f"| median relative magnitude error | {s['magnitude_rel_error_median']:.2f} | - |",
             f"| null cases attributed | {s['null_false_attributions']} of {s['null_cases']} | 0 |",
             f"| out-of-library cases attributed | {s['out_of_library_false_attributions']} of "
             f"{s['out_of_library_cases']} | 0 |",
             f"| median shrink (gap beyond scatter, Student-t loss) | {s['median_shrink']:.2f} | >= 0.5 |",
             f"| median shrink, squared z beyond scatter | {s['median_shrink_squared']:.2f} | - |",
             f"| median shrink, rms z with scatter | {s['median_shrink_raw']:.2f} | - |", "",
             "Effects drawn from the magnitude the library shows detectable (statistic >= "
             f"{s['detect_margin']:g} x the gap limit): " + ", ".join(
                 f"{e} {'not detectable' if u is None else f'from {u:.2f}'}" for e, u in s["detectable_from"].items()), "",
             "![detection statistic against magnitude](detectability.png)", "",
             "| case | kind | hidden effect | magnitude | verdict | found | magnitude | confidence | shrink |",
             "|---|---|---|---|---|---|---|---|---|"]
    f = lambda v: "" if v is None else f"{v:.2f}"  # noqa: E731
    for c in s["per_case"]:
        lines.append(f"| {c['name']} | {c['kind']} | {c['effect'] or ''} | {f(c['magnitude'])} | {c['verdict']} | "
                     f"{c['found'] or ''} | {f(c['found_magnitude'])} | {f(c['confidence'])} | {f(c['shrink'])} |")
    return "\n".join(lines) + "\n"
