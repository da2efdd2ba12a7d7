"""The paper's diagnosis as a page: gap per regime, effect ranking, the gap once the effect is added."""
import html

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from postprocess.features import FEATURES, feature_of  # noqa: E402
from postprocess.results_io import write_atomic  # noqa: E402


def explains_text(best, lim):
    """The best effect's misfit against the explains limit the record was judged by (a record
    diagnosed before the chi-square test was judged by the Student-t loss)."""
    if "chi2_explains" in lim:
        return f"a chi-square of {best['chi2']:.1f} (an effect explains up to {lim['chi2_explains']:.1f})"
    return f"{best['nll']:.1f} (an effect explains up to {lim['nll_explains']:.1f})"


SCATTER_HEAD = '<span title="the record\'s scatter about the model, z = gap / scatter: one specimen\'s seed sd over ' \
               'the record\'s specimens (none for a qualitative observation, compared with the model\'s rate), the ' \
               'error of the model\'s mean and the noise">scatter</span>'


def scatter_of(g):
    """The scatter a gap row's z is in (blank for a row that does not carry it)."""
    return f"{g['scatter']:.2g}" if "scatter" in g else ""


def beyond(g, limit):
    """A regime's row against the limit the verdict used (the rows' own flag is the looser Z_GAP)."""
    return "yes" if abs(g["z"]) > limit else "no"


def wholly_full_size(r):
    """Whether every regime of the record was compared at full size (none on the reduced specimen)."""
    full = r.get("full_size")
    return bool(r.get("verdict_at_full_size") and full and set(r["features"]) <= set(full["features"]))


def compared_on(r, specimen):
    """Which specimen each of the record's regimes was compared on."""
    full = r.get("full_size")
    if wholly_full_size(r):
        where = [f"on the full-size specimen ({full['radius_mm']:g} mm disks, seeds {', '.join(map(str, full['seeds']))}): {', '.join(r['features'])}"]
    else:
        where = [f"on the reduced specimen ({specimen['radius_mm']:g} mm disks): {', '.join(r['features']) or 'none'}"]
        if full:
            where.append(f"on the full-size specimen ({full['radius_mm']:g} mm disks): {', '.join(full['features'])}")
    return "Compared " + "; ".join(where) + "."


def fig_gaps(r, path):
    feats = r["features"]
    z = [g["z"] for g in r["gap_table"]]
    y = np.arange(len(feats))
    fig, ax = plt.subplots(figsize=(6, 0.5 * len(feats) + 1.5))
    zl = r["limits"]["z_feature"]
    ax.axvspan(-zl, zl, color="0.9", label=f"inside the per-regime limit (|z| <= {zl:.2f})")
    ax.barh(y - 0.18, z, 0.35, color=["tab:red" if f in r.get("gaps", []) else "tab:gray" for f in feats], label="baseline")
    if "after" in r:
        ax.barh(y + 0.18, [a["z"] for a in r["after"]], 0.35, color="tab:green", label=f"with {r['effect']}")
    ax.set_yticks(y, feats)
    ax.set_xlabel("gap / scatter (z): experiment - simulation")
    ax.set_title(f"Where the gap lies: {r['record']}")
    ax.legend(fontsize=7)
    fig.savefig(path, dpi=110, bbox_inches="tight")
    plt.close(fig)


def write_paper_report(out, summary):
    figs = out / "figures"
    figs.mkdir(parents=True, exist_ok=True)
    parts = ["<h1>defa-yade: sim-to-real gap diagnosis of the paper</h1>",
             f"<p>Reduced specimen: {summary['specimen']['radius_mm']:g} mm disks (the study uses the "
             "configs/specimen.json radius); the effect library is materials/effects.json; computed in "
             f"{summary['wall_time_s'] / 60:.1f} min this time (runs already in results/diagnosis-runs/ are "
             "reused). A regime has a gap when its z (gap over the seed scatter of the record's specimens and of the "
             "model's mean, and the measurement noise, combined) "
             "passes the family-wise limit z_feature calibrated on the library's own runs, or when the joint misfit "
             "does; an effect is attributed only if it brings every regime back inside its limit, otherwise the "
             "answer is unexplained. Only the regimes the resolution study finds at full size on this specimen are "
             f"compared on it: {', '.join(summary.get('features', []))}. A record's other regimes are compared on the "
             "full-size specimen, against the set-up effects simulated there; each record says where it was compared.</p>"]
    for r in summary["records"]:
        fig_gaps(r, figs / f"gaps_{r['record']}.png")
        parts.append(f"<h2>{html.escape(r['record'])}</h2><p>{compared_on(r, summary['specimen'])}</p>")
        verdict = r["verdict"]
        if verdict == "attributed":
            mi = r.get("magnitude_interval")   # absent from a record diagnosed before it was computed
            verdict += (f": <b>{r['effect']}</b> at magnitude {r['magnitude']:.2f} ("
                        + (f"95 % interval {mi[0]:.2f}-{mi[1]:.2f}; " if mi else "") + "confidence "
                        f"{r['confidence']:.2f}); once it is added, the gap beyond scatter shrinks by {100 * r['shrink']:.0f} % "
                        f"(Student-t loss; {100 * r['shrink_squared']:.0f} % in squared z, "
                        f"{100 * r['shrink_raw']:.0f} % in rms z with the scatter counted)")
        lim = r["limits"]
        best = r["ranking"][0] if r["ranking"] else None
        if r.get("alike"):
            verdict += f"; the record cannot tell it from {', '.join(r['alike'])}, which explain it as well"
        if r.get("gaps"):
            verdict += f"; regimes with a gap: <b>{', '.join(r['gaps'])}</b>"
        full = r.get("full_size")
        if r.get("verdict_at_full_size") and r["verdict"] != "no gap":
            verdict += (f" at full size ({full['radius_mm']:g} mm disks), where only the set-up effects are simulated "
                        f"({', '.join(full['effects']) or 'none'}): "
                        + ("a gap no set-up effect explains, no other effect asked" if r["verdict"] == "unexplained"
                           else "the verdict is among them"))
        if r.get("rerun_confirms") is False:
            worst = max(r["after"], key=lambda a: abs(a["z"]) + a["se_z"])
            verdict += (f" by its own rerun: {r['attributed_before_rerun']}, fitted on the signatures, rerun on held-out seeds "
                        f"leaves {worst['feature']} at z = {worst['z']:+.2f} (rerun's own error {worst['se_z']:.2f}) against "
                        f"the limit {lim['z_feature']:.2f}; candidates the data cannot tell apart: {', '.join(r['candidates'])}")
        elif r["verdict"] == "unexplained" and best:
            verdict += (f" (the closest effect, {best['effect']}, leaves a regime at |z| = {best['max_residual_z']:.1f} "
                        f"against the limit {lim['z_feature']:.2f})")
        if r.get("not_compared"):
            verdict += (f". Measured but not compared on this specimen (not at full size here, see the resolution "
                        f"study): {', '.join(r['not_compared'])}")
        w = r.get("withheld")
        if w:   # read only now: the verdict above was made without it
            verdict += (f". Scored against the set-up the record withheld ({', '.join(f'{k} {v}' for k, v in w['set_up'].items())}: "
                        f"{' and '.join(w['effects']) or 'no library effect'}): <b>{w['score']}</b>")
        parts.append(f"<p>Verdict: {verdict}.</p><p>Per-regime limit |z| &le; {lim['z_feature']:.2f}. "
                     f"Baseline misfit (Student-t -2 log L) {r['nll_baseline']:.1f} against "
                     f"the gap limit {lim['nll_baseline']:.1f}"
                     + (f"; the best effect ({best['effect']}) improves it by {best['delta_nll']:.1f} (limit "
                        f"{lim['lr']:.1f}) and leaves " + explains_text(best, lim) if best else "")
                     + f". Limits from {lim['source']}"
                     + (f" pseudo-experiments of the library's own runs ({lim['n_null']} without effect, "
                        f"{lim['n_true']} of known effect; the rule picks the right effect in "
                        f"{100 * lim['loo_top1']:.0f} % of the latter)" if "n_null" in lim else "") + ".</p>")
        sp = r.get("study_peak_tau")
        if sp and "peak_tau" in r["features"]:
            red = next(g for g in r["gap_table"] if g["feature"] == "peak_tau")
            rel = 100 * (red["simulation"] - sp["peak_tau"]) / sp["peak_tau"]
            parts.append(f"<p>Reduced against full size: the study's full-size case ({sp['radius_mm']:g} mm disks, "
                         f"{html.escape(sp['case'])}) peaks at {sp['peak_tau']:.2f} N/mm2, this reduced specimen at "
                         f"{red['simulation']:.2f} N/mm2 (mean over the seeds, {rel:+.0f} %), the experiment at "
                         f"{red['experiment']:.2f} N/mm2. The diagnosis here is of the reduced model's gap.</p>")
        parts.append("<table><tr><th>regime</th><th>experiment</th><th>simulation</th><th>seed sd</th><th>noise</th>"
                     f"<th>{SCATTER_HEAD}</th><th>gap %</th><th>z</th><th>beyond {lim['z_feature']:.2f}</th><th>with effect</th></tr>")
        after = {a["feature"]: a for a in r.get("after", [])}
        for g in r["gap_table"]:
            a = after.get(g["feature"])
            with_effect = "" if a is None else f"{a['simulation']:.3g} (z {a['z']:+.2f})"
            parts.append(f"<tr><td>{g['feature']} ({FEATURES[feature_of(g['feature'])][0]})</td><td>{g['experiment']:.3g}</td>"
                         f"<td>{g['simulation']:.3g}</td><td>{g['seed_sd']:.2g}</td><td>{g['noise']:.2g}</td>"
                         f"<td>{scatter_of(g)}</td><td>{g['gap_pct']:+.1f}</td><td>{g['z']:+.2f}</td><td>{beyond(g, lim['z_feature'])}</td>"
                         f"<td>{with_effect}</td></tr>")
        parts.append("</table>")
        if full and not wholly_full_size(r):   # a wholly full-size record's table above is the full-size one
            parts.append(f"<p>Regimes this specimen does not reproduce, compared on the full-size specimen "
                         f"({full['radius_mm']:g} mm disks, seeds {full['seeds']}, set {html.escape(full['material_set'])}; "
                         f"limit |z| &le; {full['z_limit']:.2f}, family-wise for {len(full['features'])}):</p>"
                         "<table><tr><th>regime</th><th>experiment</th><th>simulation</th><th>seed sd</th><th>noise</th>"
                         f"<th>{SCATTER_HEAD}</th><th>z</th><th>beyond {full['z_limit']:.2f}</th></tr>")
            for g in full["gap_table"]:
                parts.append(f"<tr><td>{g['feature']} ({FEATURES[feature_of(g['feature'])][0]})</td><td>{g['experiment']:.3g}</td>"
                             f"<td>{g['simulation']:.3g}</td><td>{g['seed_sd']:.2g}</td><td>{g['noise']:.2g}</td>"
                             f"<td>{scatter_of(g)}</td><td>{g['z']:+.2f}</td><td>{beyond(g, full['z_limit'])}</td></tr>")
            parts.append("</table>")
        if r.get("absorbed"):
            parts.append(f"<p>Baseline: the determined set <b>{html.escape(r['material_set'])}</b> (make determine). What its "
                         "parameters absorbed, regime by regime, against the record's own set; the gap left is the "
                         "model-form gap the effects are asked about:</p><table><tr><th>regime</th><th>experiment</th>"
                         "<th>record's set</th><th>z</th><th>determined set</th><th>z</th></tr>")
            for a in r["absorbed"]:
                parts.append(f"<tr><td>{a['feature']}</td><td>{r['gap_table'][r['features'].index(a['feature'])]['experiment']:.3g}</td>"
                             f"<td>{a['paper_set']:.3g}</td><td>{a['z_paper_set']:+.2f}</td><td>{a['determined_set']:.3g}</td>"
                             f"<td>{a['z_determined_set']:+.2f}</td></tr>")
            parts.append("</table>")
        parts.append("<table><tr><th>effect</th><th>fitted magnitude</th><th>-2 log L</th><th>improvement</th>"
                     "<th>chi2</th><th>Akaike weight</th></tr>")
        for k in r["ranking"]:
            parts.append(f"<tr><td>{k['effect']}</td><td>{k['magnitude']:.2f}</td><td>{k['nll']:.1f}</td>"
                         f"<td>{k['delta_nll']:+.1f}</td><td>{k['chi2']:.1f}</td><td>{k['weight']:.2f}</td></tr>")
        parts.append("</table>")
        if "revealable_from" in r:
            seen = [f"{e} (from u = {u:.2f})" for e, u in r["revealable_from"].items() if u is not None]
            parts.append("<p>With this record's regimes and noise, " + (
                f"these effects would show as a gap: {', '.join(seen)}; the others cannot be told from scatter by "
                "this record, whatever their size.</p>" if seen else
                "no library effect would show as a gap, whatever its size: the record cannot tell any of them "
                "from scatter.</p>"))
        parts.append(f"<img src='figures/gaps_{r['record']}.png' style='max-width:60%'>")
    if summary.get("combined"):
        parts.append("<h2>The records together</h2><p>Each record is one specimen; features measured in all of them "
                     "combine (Stouffer's z = sum z / sqrt(n), the specimens being independent):</p>"
                     "<table><tr><th>regime</th><th>records</th><th>combined z</th><th>verdict</th></tr>")
        for c in summary["combined"]:
            parts.append(f"<tr><td>{c['feature']}</td><td>{c['n']}</td><td>{c['z']:+.2f}</td><td>{c['verdict']}</td></tr>")
        parts.append("</table>")
        gaps = [c["feature"] for c in summary["combined"] if c["verdict"] == "gap"]
        if gaps and not any(r["verdict"] == "attributed" for r in summary["records"]):
            parts.append(f"<p>Together the records show a gap in {', '.join(gaps)} that no record's overall verdict confirmed, so "
                         "no record's effect ranking was put to the test. A measured tau-gamma curve "
                         "(materials/experiments/README.md) would add stiffness, strain at peak and softening to "
                         "each record.</p>")
    page = ("<html><head><meta charset='utf-8'><title>defa-yade diagnosis</title><style>body{font-family:sans-serif;"
            "max-width:1100px;margin:auto} td,th{border:1px solid #ccc;padding:3px 6px}</style></head><body>"
            + "\n".join(parts) + "<p><a href='../report/index.html'>the study report</a></p></body></html>")
    write_atomic(out / "report.html", page)
