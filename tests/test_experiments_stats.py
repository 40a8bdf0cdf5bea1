"""Mean and 95% confidence interval on hand-made numbers."""

import math

import pytest

from ultra_lite.experiments.stats import fmt_ci, mean_ci, t975


def test_mean_ci_hand_computed():
    # values 1, 2, 3: mean 2, sd 1, n 3 -> half width t(2) * 1 / sqrt(3) = 4.303 / 1.7320508
    m, h = mean_ci([1.0, 2.0, 3.0])
    assert m == pytest.approx(2.0)
    assert h == pytest.approx(4.303 / math.sqrt(3), rel=1e-9)


def test_single_value_has_no_interval():
    m, h = mean_ci([5.0])
    assert m == 5.0 and math.isnan(h)
    assert fmt_ci(m, h) == "5.00"


def test_identical_values_have_zero_width():
    assert mean_ci([4.0, 4.0, 4.0, 4.0]) == (4.0, 0.0)


def test_t_quantiles():
    assert t975(1) == 12.706 and t975(4) == 2.776 and t975(100) == 1.960
    with pytest.raises(ValueError, match="dof=0"):
        t975(0)


def test_nan_values_are_ignored():
    m, h = mean_ci([1.0, float("nan"), 3.0])
    assert m == 2.0 and h == pytest.approx(12.706 * math.sqrt(2) / math.sqrt(2))
