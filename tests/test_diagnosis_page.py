"""The diagnosis page says where each record was compared, with one gap table per specimen."""
from inverse.pages.diagnosis import write_paper_report

LIMITS = {"z_feature": 2.58, "nll_baseline": 8.8, "lr": 11.5, "source": "leave-one-seed-out"}


def gap(feature, z):
    return {"feature": feature, "experiment": 1.0, "simulation": 0.0, "seed_sd": 0.1, "noise": 0.3,
            "gap_pct": float("nan"), "z": z, "verdict": "gap" if abs(z) > 2.58 else "no gap"}


def full_size(feature, z):
    return {"radius_mm": 2.5, "seeds": [11, 12], "material_set": "wc0.6-test", "features": [feature],
            "z_limit": 2.58, "gap_table": [gap(feature, z)], "gaps": [feature], "effects": ["prestress"]}


def record(name, features, table, **extra):
    return {"record": name, "features": features, "gap_table": table, "verdict": "unexplained", "gaps": features,
            "limits": LIMITS, "ranking": [], "nll_baseline": 9.0, **extra}


def page(tmp_path, records):
    write_paper_report(tmp_path, {"specimen": {"radius_mm": 5.0, "reduced": True}, "features": ["peak_tau"],
                                  "wall_time_s": 60.0, "records": records})
    return (tmp_path / "report.html").read_text()


def test_a_record_compared_only_at_full_size_has_one_table_named_so(tmp_path):
    r = record("prelim", ["failure_outside"], [gap("failure_outside", 2.79)], verdict_at_full_size=True,
               full_size=full_size("failure_outside", 3.33))
    html = page(tmp_path, [r])
    assert "Compared on the full-size specimen (2.5 mm disks, seeds 11, 12): failure_outside." in html
    assert "reduced specimen (5 mm disks):" not in html
    assert html.count("<th>regime</th>") == 1 and "+2.79" in html and "+3.33" not in html


def test_a_reduced_record_with_a_full_size_check_shows_both_specimens(tmp_path):
    r = record("paper", ["peak_tau"], [gap("peak_tau", 1.0)], full_size=full_size("plate_cracking", 0.5))
    r["verdict"], r["gaps"] = "no gap", []
    html = page(tmp_path, [r])
    assert ("Compared on the reduced specimen (5 mm disks): peak_tau; on the full-size specimen "
            "(2.5 mm disks): plate_cracking.") in html
    assert html.count("<th>regime</th>") == 2 and "+0.50" in html


def test_a_regime_row_reads_against_the_limit_the_verdict_used(tmp_path):
    """z 2.02 is beyond the rows' loose flag (2.0) but inside the record's limit 2.58: the row must not say gap."""
    r = record("prelim", ["failure_outside"], [gap("failure_outside", 2.02)], verdict_at_full_size=True,
               full_size=full_size("failure_outside", 2.02))
    r["verdict"], r["gaps"] = "no gap", []
    r["gap_table"][0]["verdict"] = "gap"
    html = page(tmp_path, [r])
    assert "<th>beyond 2.58</th>" in html and "<td>+2.02</td><td>no</td>" in html
    r["gap_table"][0]["z"] = 2.79
    assert "<td>+2.79</td><td>yes</td>" in page(tmp_path, [r])


def test_a_regime_row_shows_the_scatter_its_z_is_in(tmp_path):
    """A qualitative observation's z is in the noise and the model mean's error, not the seed sd beside it."""
    g = {**gap("failure_outside", 2.88), "seed_sd": 0.35, "scatter": 0.347}
    r = record("prelim", ["failure_outside"], [g], verdict_at_full_size=True, full_size=full_size("failure_outside", 2.88))
    html = page(tmp_path, [r])
    assert ">scatter</span></th>" in html and "<td>0.35</td><td>0.3</td><td>0.35</td><td>+nan</td><td>+2.88</td>" in html
    assert "<td>0.1</td><td>0.3</td><td></td>" in page(tmp_path, [record("x", ["peak_tau"], [gap("peak_tau", 1.0)])])
