"""The friction-series fit takes the series and the Table 2 test-set case, nothing else."""
from types import SimpleNamespace as NS

import pytest

from postprocess.report_tables import friction_fit


def case(series, name, sn, tau):
    return NS(series=series, mat={"wc": "0.6", "name": name}, sigma_n=sn, peak_tau=tau)


def test_rate_check_and_eq_cases_stay_out_of_the_fit():
    cases = [case("table2", "wc0.6-test", 0.0, 4.0), case("friction", "wc0.6-test", 1.0, 4.5),
             case("friction", "wc0.6-test", 2.0, 5.0), case("rate_check", "wc0.6-test", 0.0, 3.0),
             case("table2", "wc0.6-eq", 0.0, 9.0)]
    fit = friction_fit(cases, "0.6")
    assert fit["C_macro"] == pytest.approx(4.0) and fit["mu_macro"] == pytest.approx(0.5)
    assert fit["sigma_n"] == [0.0, 1.0, 2.0]



def test_gamma_reversal_is_the_largest_fall_before_the_peak_with_its_cracks():
    """Hand-made: gamma rises to 150e-6, falls to 130e-6 as two cut-offs open, rises again; after the
    peak it falls further, which does not count."""
    import pandas as pd
    from postprocess.report_tables import gamma_reversals
    h = pd.DataFrame({"tau": [1e6, 2e6, 2.1e6, 2.2e6, 3e6, 1e6], "gamma": [50e-6, 150e-6, 130e-6, 140e-6, 200e-6, 0.0],
                      "n_tension_cutoff": [0, 1, 3, 3, 5, 9]})
    r = gamma_reversals(NS(id="x", hist=h))
    assert r["gamma_fall_1e-6"] == pytest.approx(20.0) and (r["cutoffs_from"], r["cutoffs_to"]) == (1, 3)
    assert (r["tau_from"], r["tau_to"]) == (pytest.approx(2.0), pytest.approx(2.1))
    assert gamma_reversals(NS(id="y", hist=h.iloc[[0, 1, 4]].reset_index(drop=True))) is None
