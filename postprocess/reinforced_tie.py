"""The report's section on the reinforced tie (configs/study.json: reinforced_tension): its curve
against the closed-form yield plateau of its bars, and its bars replayed step by step against the
reference's bar law (postprocess.bar_replay)."""
import numpy as np

from materials import params
from postprocess import bar_replay
from postprocess.figures import fig_reinforced_tie

MPA = params.MPA


def plateau_reached(hist, events):
    """The mean stress (Pa) between the first bar yield and the first rupture (or the run's end), and
    that span's rows; None where no bar yielded."""
    yields = [s for s, m in events if m == "steel_yield"]
    if not yields:
        return None, 0
    ends = [s for s, m in events if m == "steel_rupture"]
    span = hist[(hist["step"] > min(yields)) & (hist["step"] < (min(ends) if ends else np.inf))]
    return (float(span["stress"].mean()) if len(span) else None), len(span)


def section(c, figs):
    """Markdown lines of the tie c (a report Case) and its figure, drawn into figs."""
    bars = c.dir / "bars.npz"
    columns = len(c.case["tension"]["bar_columns"])
    closed = bar_replay.yield_plateau(bars, columns)
    rep = bar_replay.replay(bars)
    d = np.load(bars)
    events = sorted(zip(d["event_step"].tolist(), d["event_mode"].tolist()))
    fig = fig_reinforced_tie(c.hist, closed, events, figs)
    reached, rows = plateau_reached(c.hist, events)
    blk = c.case["tension"]
    until = "the first rupture" if any(m == "steel_rupture" for _, m in events) else "the run's end (no bar broke)"
    cracked = c.hist[c.hist["events"] > 0]
    first = f"{cracked['stress'].iloc[0] / MPA:.2f} N/mm2" if len(cracked) else "no stress reached"
    lines = [f"A {blk['width']:g} x {blk['height']:g} mm block of {c.mat['name']} in direct tension with "
             f"{columns} {'bar' if columns == 1 else 'bars'} of the assumed steel along it (materials/assumed.json), held with the block's ends. "
             f"Its first concrete link breaks at {first}; once the concrete has cracked through, only the bars carry "
             f"the load. Their yield force over the block's section is {closed / MPA:.3f} N/mm2 "
             "(closed form); " + (f"the tie holds {reached / MPA:.3f} N/mm2 on average over the {rows} history rows "
                                  f"between the first yield and {until} ({100 * (reached / closed - 1):+.2f} %)"
                                  if reached else "no bar yielded") + ".", "",
             f"![reinforced_tie]({fig})", "",
             f"The bars replayed outside the engine (postprocess/bar_replay.py: each segment's length rebuilt from the "
             f"ends the run recorded at each of its {rep['steps']} steps, its force from postprocess/reference_law.py's "
             f"bar law): {rep['segments']} segments, events "
             + (", ".join(f"{m.replace('_', ' ')} {n}" for m, n in sorted(rep["events_by_mode"].items())) or "none")
             + f"; the engine's events {'agree with the reference on every step' if rep['events_agree'] else 'DIFFER from the reference'}"
             f", its forces within {rep['max_force_difference_rel']:.1e} of the yield force."]
    return lines
