"""Mean and 95% confidence interval on hand-made numbers."""

import math

import numpy as np
import pytest

from ultra_lite.stats import fmt_ci, mean_ci, mean_ci_along, t975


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


def test_detectable_difference_is_the_separation_threshold():
    """A verdict's power: two samples whose means differ by just more than the detectable
    difference are separated, by just less are not."""
    from ultra_lite.experiments.report import detectable_difference, separated_values

    a = [10.0, 11.0, 12.0, 13.0, 14.0]
    d = detectable_difference(a, a)
    assert d > 0
    shifted = lambda delta: [x + delta for x in a]  # noqa: E731
    assert separated_values(shifted(d * 1.01), a)[0]
    assert not separated_values(shifted(d * 0.99), a)[0]
    assert math.isnan(detectable_difference([1.0], a))  # one seed: no interval, no power


def test_every_compared_claim_states_its_power():
    from ultra_lite.experiments.report import claims, console_report

    results = []
    for name, base in (("Random", 5.0), ("A3C (learn from scratch)", 20.0), ("DIAYN", 18.0), ("Curiosity", 21.0),
                       ("ULTRA", 27.0)):
        for seed in range(3):
            v = base + seed
            results.append({"method": name, "seed": seed, "metrics": {"success_all": v, "spl_all": v / 2,
                                                                       "success_l5": v / 3, "spl_l5": v / 6}})
    cs = {c.key: c for c in claims(results)}
    for key in ("ordering", "spl_gain", "long_horizon"):
        assert "points of" in cs[key].power, (key, cs[key].power)
    assert cs["k_curve"].power == ""  # nothing compared: no power claimed
    assert "Power: the smallest difference from Random" in " ".join(console_report(results).split())


def test_mean_ci_along_is_mean_ci_per_position():
    m, h, n = mean_ci_along([[1.0, 2.0], [3.0, 2.0], [5.0, 2.0]])
    np.testing.assert_allclose(m, [3.0, 2.0])
    np.testing.assert_allclose(h, [4.303 * 2.0 / math.sqrt(3), 0.0])
    assert n == 3
    assert mean_ci([1.0, 3.0, 5.0]) == pytest.approx((m[0], h[0]))


def test_mean_ci_along_one_seed_has_no_interval():
    m, h, n = mean_ci_along([[1.0, 2.0, 4.0]])
    np.testing.assert_allclose(m, [1.0, 2.0, 4.0])
    assert n == 1 and np.isnan(h).all()
