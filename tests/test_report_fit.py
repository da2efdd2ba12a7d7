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

