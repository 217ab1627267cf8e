"""The dense grid of run(dt=...) against the rigid body's closed form under sample and hold:
with u held, x1 and x2 are linear in the elapsed time s and x3 = x3k + eta (x1k x2k s +
(x1k u2 + x2k u1) s^2/2 + u1 u2 s^3/3). Tolerances: states 1e-8, instants 1e-9 s."""

import math

import numpy as np
import pytest

import selftrig

NU = [0.42, 61.1945, 10.0, 1e-6]
ETA = 8.0

TEXT = f"""
name = "rigid body, exact"
[model]
states = ["x1", "x2", "x3"]
inputs = ["u1", "u2"]
dynamics = ["u1", "u2", "eta*x1*x2"]
[model.parameters.eta]
nominal = 1.0
actual = {ETA}
range = [1.0, 8.2]
[controller]
law = ["-x1*x2 - 2*x2*x3 - x1 - x3", "2*x1*x2*x3 + 3*x3^2 - x2"]
[simulation]
horizon = 1.0
rtol = 1e-12
atol = 1e-14
[initial_conditions]
points = [[0.6, -0.5, 0.4], [-0.2, 0.3, 0.9]]
[[strategy]]
name = "robust"
kind = "robust"
nu = {NU}
[[strategy]]
name = "continuous"
kind = "continuous"
"""


def kappa(x):
    x1, x2, x3 = x
    return np.array([-x1 * x2 - 2 * x2 * x3 - x1 - x3, 2 * x1 * x2 * x3 + 3 * x3 * x3 - x2])


def hold(x, u, s):
    x1, x2, x3 = x
    u1, u2 = u
    return np.array([x1 + u1 * s, x2 + u2 * s, x3 + ETA * (x1 * x2 * s + (x1 * u2 + x2 * u1) * s**2 / 2 + u1 * u2 * s**3 / 3)])


def exact_holds(x0, horizon):
    t, x, out = 0.0, np.array(x0, dtype=float), []
    while t < horizon:
        out.append((t, x))
        r = math.sqrt(float(x @ x))
        h = math.log1p(NU[0] / (NU[2] * r + NU[3])) / NU[1]
        t_next = min(t + h, horizon)
        x = hold(x, kappa(x), t_next - t)
        t = t_next
    return out


@pytest.mark.parametrize("run", [0, 1])
def test_dense_grid_matches_the_closed_form(run):
    sc = selftrig.Scenario.from_toml(TEXT)
    res = sc.run(dt=0.01)
    tr = res.trajectory("robust", run)
    holds = exact_holds(sc.initial_conditions[run], 1.0)
    assert len(tr.t_k) == len(holds)
    np.testing.assert_allclose(tr.t_k, [h[0] for h in holds], rtol=0, atol=1e-9)
    assert tr.t.shape == (101,) and tr.x.shape == (101, 3) and tr.u.shape == (101, 2)
    np.testing.assert_array_equal(tr.t, np.minimum(np.arange(101) * 0.01, 1.0))
    for j, t in enumerate(tr.t):
        tk, xk = [h for h in holds if h[0] <= t][-1]
        u = kappa(xk)
        np.testing.assert_allclose(tr.x[j], hold(xk, u, t - tk), rtol=0, atol=1e-8)
        np.testing.assert_allclose(tr.u[j], u, rtol=0, atol=1e-8)


def test_continuous_grid_input_is_kappa_of_the_state():
    tr = selftrig.Scenario.from_toml(TEXT).run(dt=0.02).trajectory("continuous", 0)
    np.testing.assert_allclose(tr.u, np.array([kappa(x) for x in tr.x]), rtol=0, atol=1e-12)


def test_dt_errors():
    sc = selftrig.Scenario.from_toml(TEXT)
    with pytest.raises(selftrig.SelftrigError, match="dt must be a positive"):
        sc.run(dt=-1.0)
    with pytest.raises(selftrig.SelftrigError, match="larger dt"):
        sc.run(dt=1e-9)


def test_to_control_uses_the_grid():
    pytest.importorskip("control")
    res = selftrig.Scenario.from_toml(TEXT).run(dt=0.01)
    d = res.to_control("robust", 0)
    tr = res.trajectory("robust", 0)
    np.testing.assert_array_equal(d.time, tr.t)
    np.testing.assert_array_equal(np.asarray(d.inputs).T, tr.u)
    assert list(d.input_labels) == ["u1", "u2"]
