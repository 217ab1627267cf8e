"""The vectorised sampler formulas against their closed forms (relative 1e-14)."""

import numpy as np
import pytest

import selftrig
from selftrig import sampler

NU1 = [0.42, 61.1945, 10.0, 1e-6]


def test_robust_interval_closed_form():
    r = np.linspace(0.0, 50.0, 1001)
    h = sampler.robust_interval(r, NU1)
    nu0, nu1, nu2, nu3 = NU1
    np.testing.assert_allclose(h, np.log1p(nu0 / (nu2 * r + nu3)) / nu1, rtol=1e-14)
    assert isinstance(sampler.robust_interval(1.0, NU1), float)
    assert sampler.robust_interval(np.ones((3, 4)), NU1).shape == (3, 4)


def test_lebesgue_interval_closed_form():
    r = np.geomspace(1e-6, 1e3, 200)
    L, M1, M2, delta, wbar = 61.1945, 2.414, 1.0, 2.8, 0.6
    np.testing.assert_allclose(
        sampler.lebesgue_interval(r, L, M1, M2, delta, wbar), np.log1p(delta / (M1 * r + M2 * wbar)) / L, rtol=1e-14
    )


def test_tuning_rule_values_and_supremum():
    # With nu1 = L and M2 = 0 the left-hand side is L M1 r nu0/(nu2 r + nu3), increasing in r:
    # the supremum is the limit L M1 nu0/nu2 as r -> inf.
    nu = [0.42, 61.1945, 10.0, 1e-6]
    L, M1 = 61.1945, 1.0
    r = np.geomspace(1e-3, 1e3, 50)
    np.testing.assert_allclose(
        sampler.tuning_rule_values(r, nu, L, M1), L * M1 * r * nu[0] / (nu[2] * r + nu[3]), rtol=1e-12
    )
    t = sampler.tuning_rule(nu, L, M1, delta=2.8)
    assert t.argmax == float("inf")
    assert abs(t.value - L * M1 * nu[0] / nu[2]) <= 1e-12 * t.value
    assert t.upper >= t.value
    assert t.satisfied is True  # 2.57 <= 2.8
    # The paper's Table 1 tuning is not covered with M1 = 2.414 (docs/src/explanation/errata.md).
    assert sampler.tuning_rule(nu, L, 2.414, delta=2.8).satisfied is False
    assert sampler.tuning_rule(nu, L, 2.414).satisfied is None


def test_bad_parameters_raise():
    with pytest.raises(selftrig.SelftrigError, match="nu"):
        sampler.robust_interval([1.0], [0.0, 1.0, 1.0, 1.0])


def test_a_negative_r_raises_naming_the_argument():
    """r is |x_k|: a negative entry is refused, not read as |r| (h(-1) was h(1))."""
    nu = NU1
    calls = [
        lambda r: sampler.robust_interval(r, nu),
        lambda r: sampler.lebesgue_interval(r, 61.1945, 2.414, 1.0, 2.8, 0.6),
        lambda r: sampler.tuning_rule_values(r, nu, 61.1945, 1.0),
    ]
    for f in calls:
        with pytest.raises(ValueError, match=r"r is \|x_k\|, a norm, and must not be negative: r\[1\] = -0.5"):
            f([0.1, -0.5, 1.0])
        with pytest.raises(ValueError, match=r"must not be negative: r\[0, 1\] = -2.0"):
            f(np.array([[1.0, -2.0], [-3.0, 0.0]]))
        with pytest.raises(ValueError, match=r"must not be negative: r = -1.0"):
            f(-1.0)
        # Zero (also -0.0) and positive r are as before; NaN stays NaN.
        out = f([0.0, -0.0, 0.5, float("nan")])
        assert out[0] == out[1] and np.isnan(out[3]) and np.isfinite(out[2])
