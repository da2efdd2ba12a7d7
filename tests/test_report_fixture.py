"""The study report from a committed set of case folders (tests/fixtures/study-tiny, made by a
tiny study): no YADE. Its tables are real tables in a browser, its figures load, and its numbers
are those of the case files."""
import json
import shutil
from pathlib import Path

import matplotlib.image as mpimg
import pandas as pd
import pytest

from tests import browser

FIXTURE = Path(__file__).parent / "fixtures" / "study-tiny"


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    root = tmp_path_factory.mktemp("results")
    shutil.copytree(FIXTURE, root / "tiny")
    mp = pytest.MonkeyPatch()
    mp.setenv("DEFA_RESULTS", str(root))
    from postprocess import report as rep
    out = rep.build("tiny")
    yield out, root
    mp.undo()


def test_every_case_in_the_table_with_its_own_numbers(report):
    out, root = report
    table = pd.read_csv(out / "cases.csv")
    folders = [d for d in (root / "tiny").iterdir() if d.is_dir()]
    assert len(table) == len(folders)
    for d in folders:
        h = pd.read_csv(d / "history.csv")
        run = json.loads((d / "run.json").read_text())
        row = table[table.case == run["case"]["case_id"]].iloc[0]
        assert row["peak_tau_N/mm2"] == pytest.approx(h.tau.max() / 1e6)
        assert row["steps"] == run["steps"] and row["stop_reason"] == run["stop_reason"]


def test_figures_are_images(report):
    out, _ = report
    md = (out / "index.md").read_text()
    imgs = [p.split("](")[1].rstrip(")") for p in md.split() if p.startswith("![")]
    assert len(imgs) >= 9
    for p in imgs:
        assert mpimg.imread(out / p).shape[0] > 100, p


@pytest.mark.skipif(browser.CHROMIUM is None, reason="chromium is installed by make setup")
def test_report_renders_in_a_browser(report, tmp_path):
    out, _ = report
    seen, shot = browser.render(out / "index.html", tmp_path)
    assert seen is not None, "the page did not load"
    assert seen["images"] and all(ok for _, ok in seen["images"]), [s for s, ok in seen["images"] if not ok]
    assert len(seen["tables"]) >= 4
    for t in seen["tables"]:
        assert t["header"] and all(n == len(t["header"]) for n in t["rows"]), t
    assert len(seen["headings"]) == len(set(seen["headings"])), seen["headings"]   # no section twice
    assert "|---" not in seen["text"] and "`" not in seen["text"]                  # no Markdown left over
    assert shot.exists() and mpimg.imread(shot).std() > 0.01                        # the screenshot is not blank
    assert [h for h, _ in seen["sections"]] == seen["headings"]                     # one screenshot per section
    for h, p in seen["sections"]:
        img = mpimg.imread(p)
        assert img.shape[0] > 40 and img.std() > 0.01, h                             # drawn, not blank


def test_case_features_from_the_fixture():
    from postprocess import features
    for d in (p for p in FIXTURE.iterdir() if p.is_dir()):
        f = features.case_features(d)
        h = pd.read_csv(d / "history.csv")
        assert f["peak_tau"] == pytest.approx(h.tau.max() / 1e6)
        assert f["onset_tau"] <= f["peak_tau"] + 1e-9 and 0 <= f["outside_fraction"] <= 1, f


def test_a_custom_set_with_any_wc_reports(tmp_path):
    """A material set whose w/c the paper does not have runs through the report (no paper row)."""
    root = tmp_path / "results"
    shutil.copytree(FIXTURE, root / "tiny")
    for run in (root / "tiny").glob("*/run.json"):
        r = json.loads(run.read_text())
        r["case"]["material"].update(wc="0.5", name="mine-0.5")
        run.write_text(json.dumps(r))
    mp = pytest.MonkeyPatch()
    mp.setenv("DEFA_RESULTS", str(root))
    try:
        from postprocess import report as rep
        out = rep.build("tiny")
        assert "No case of this study has a paper value" in (out / "index.md").read_text()
        assert len(pd.read_csv(out / "cases.csv")) == 4
    finally:
        mp.undo()


def test_a_case_folder_the_study_did_not_list_is_not_reported(tmp_path, monkeypatch):
    """An earlier model version's folder stays on disk (reused if asked for) but is not the study's."""
    shutil.copytree(FIXTURE, tmp_path / "tiny")
    stale = tmp_path / "tiny" / "wc0.6-test-sn0-0000000000"
    shutil.copytree(FIXTURE / "wc0.6-test-sn0-0873f1fc7a", stale)
    monkeypatch.setenv("DEFA_RESULTS", str(tmp_path))
    from postprocess import report as rep
    assert stale.name not in {c.id for c in rep.load_cases("tiny")}
    assert len(rep.load_cases("tiny")) == len(json.loads((FIXTURE / "study.json").read_text())["cases"])


def test_table2_opens_the_report_with_the_shipped_determination(tmp_path, monkeypatch):
    """A study that lists the paper's records: the first table is Table 2 reproduced, its determined
    column the shipped determination's own seed means, comparison.csv the same rows."""
    from postprocess.results_io import SHIPPED
    shipped = json.loads((SHIPPED / "determine" / "paper-wc0.6.json").read_text())
    shutil.copytree(FIXTURE, tmp_path / "tiny")
    listed = json.loads((FIXTURE / "study.json").read_text())
    listed["study"]["determined_sets"] = ["paper-wc0.6"]
    (tmp_path / "tiny" / "study.json").write_text(json.dumps(listed))
    (tmp_path / "materials").mkdir()
    (tmp_path / "materials" / "calibration.json").write_text(json.dumps({
        "spec": {"E_tolerance_pct": 3.0, "nu_tolerance": 0.02},
        "cases": [{"assembly": "hex", "material_set": "wc0.6-test", "E_measured": 25.5e9, "nu_measured": 0.147}]}))
    monkeypatch.setenv("DEFA_RESULTS", str(tmp_path))
    from postprocess import report as rep
    out = rep.build("tiny")
    md = (out / "index.md").read_text()
    assert md.index("## The paper's Table 2 reproduced") < md.index("|")       # the first table
    cmp = pd.read_csv(out / "comparison.csv")
    det = cmp[(cmp.case == "det-paper-wc0.6") & (cmp.quantity == "peak_tau")].iloc[0]
    assert det.simulation == pytest.approx(shipped["simulated"]["peak_tau"]["mean"]) and det.experiment == 5.4
    assert set(cmp[cmp.case == "det-paper-wc0.6"].quantity) >= {"peak_tau", "mu", "ft", "E", "nu"}
    assert "materials/determined/determine/paper-wc0.6.json" in md and "make ship-determinations" in md


def test_the_validation_scores_from_the_log_are_in_the_report(report):
    out, _ = report
    md = (out / "index.md").read_text()
    page = (Path(__file__).resolve().parent.parent / "validation" / "scores.md").read_text()
    assert "## The gap diagnosis, scored on seeds it was not tuned on" in md
    table = [line for line in page.splitlines() if line.startswith("| revealable effect records")]
    assert table and all(line in md for line in table)
