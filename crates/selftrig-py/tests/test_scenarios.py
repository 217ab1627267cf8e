"""Scenarios built in Python: from dicts (with sympy), from python-control, and round trips."""

import numpy as np
import pytest

import selftrig

PENDULUM_TOML = """
name = "pendulum"

[model]
states = ["theta", "omega"]
inputs = ["tau"]
dynamics = ["omega", "-(g/l)*sin(theta) - 3/2*omega + tau"]

[model.parameters.g]
nominal = 9.81
actual = 9.5
range = [9.0, 10.0]

[model.parameters.l]
nominal = 1.0
actual = 1.1
range = [0.9, 1.2]

[controller]
law = ["-4*theta - 2*omega + (g/l)*sin(theta)"]

[simulation]
horizon = 3.0

[initial_conditions]
points = [[0.5, 0.0], [-0.2, 0.3]]

[[strategy]]
name = "continuous"
kind = "continuous"

[[strategy]]
name = "event"
kind = "event"
rule = "relative"
c = 0.1

[[strategy]]
name = "robust"
kind = "robust"
nu = [0.3, 5.0, 4.0, 0.1]
"""


def pendulum_dict(sp):
    # Symbols created in an order that does not sort like the states (omega < theta).
    theta, omega, tau, g, l = sp.symbols("theta omega tau g l")
    return {
        "name": "pendulum",
        "model": {
            "states": ["theta", "omega"],
            "inputs": ["tau"],
            "dynamics": [omega, -(g / l) * sp.sin(theta) - sp.Rational(3, 2) * omega + tau],
            "parameters": {
                "g": {"nominal": 9.81, "actual": 9.5, "range": [9.0, 10.0]},
                "l": {"nominal": 1.0, "actual": 1.1, "range": [0.9, 1.2]},
            },
        },
        "controller": {"law": [-4 * theta - 2 * omega + (g / l) * sp.sin(theta)]},
        "simulation": {"horizon": 3.0},
        "initial_conditions": {"points": [[0.5, 0.0], [-0.2, 0.3]]},
        "strategy": [
            {"name": "continuous", "kind": "continuous"},
            {"name": "event", "kind": "event", "rule": "relative", "c": 0.1},
            {"name": "robust", "kind": "robust", "nu": [0.3, 5.0, 4.0, 0.1]},
        ],
    }


def close_documents(a, b, rtol):
    """The same document up to `rtol` in every number (sympy may reorder sums)."""
    if isinstance(a, dict):
        assert a.keys() == b.keys()
        for k in a:
            close_documents(a[k], b[k], rtol)
    elif isinstance(a, list):
        assert len(a) == len(b)
        for x, y in zip(a, b):
            close_documents(x, y, rtol)
    elif isinstance(a, float) and isinstance(b, float):
        assert abs(a - b) <= rtol * max(abs(a), abs(b), 1e-300), (a, b)
    else:
        assert a == b


def test_sympy_pendulum_equals_the_toml_plant():
    sp = pytest.importorskip("sympy")
    built = selftrig.Scenario.from_dict(pendulum_dict(sp))
    written = selftrig.Scenario.from_toml(PENDULUM_TOML, name="pendulum.toml")
    assert built.states == ["theta", "omega"]
    assert "sin(theta)" in built.to_toml() and "3*omega/2" in built.to_toml() and "**" not in built.to_toml()
    # sympy writes the same expressions with its own term order: equal to rounding (1e-12).
    close_documents(built.run().to_dict(), written.run().to_dict(), 1e-9)


def test_to_toml_round_trips_exactly():
    sp = pytest.importorskip("sympy")
    a = selftrig.Scenario.from_dict(pendulum_dict(sp))
    b = selftrig.Scenario.from_toml(a.to_toml())
    assert a.run().to_json() == b.run().to_json()


def test_expression_of_sympy_objects():
    sp = pytest.importorskip("sympy")
    x, y = sp.symbols("x y")
    assert selftrig.expression(x**3 + sp.Abs(y)) in ("x^3 + abs(y)", "abs(y) + x^3")
    assert selftrig.expression(sp.Rational(3, 2) * x) == "3*x/2"
    assert selftrig.expression("x^2") == "x^2"


LINEAR_TOML = """
name = "linear"

[model]
states = ["x1", "x2"]
inputs = ["u1"]
dynamics = ["x2", "-2.0*x1 + 0.5*x2 + u1"]

[controller]
law = ["-3.0*x1 - 2.5*x2"]

[simulation]
horizon = 5.0

[initial_conditions]
sphere = { radius = 1.0, count = 4 }

[[strategy]]
name = "continuous"
kind = "continuous"

[[strategy]]
name = "periodic 50 ms"
kind = "periodic"
period = 0.05
"""

A = np.array([[0.0, 1.0], [-2.0, 0.5]])
B = np.array([[0.0], [1.0]])
K = np.array([[3.0, 2.5]])


def linear_kwargs():
    return dict(
        simulation={"horizon": 5.0},
        initial_conditions={"sphere": {"radius": 1.0, "count": 4}},
        strategies=[
            {"name": "continuous", "kind": "continuous"},
            {"name": "periodic 50 ms", "kind": "periodic", "period": 0.05},
        ],
    )


def test_linear_from_numpy_equals_the_hand_written_scenario():
    sc = selftrig.linear(A, B, K, **linear_kwargs())
    hand = selftrig.Scenario.from_toml(LINEAR_TOML)
    assert sc.run().to_json() == hand.run().to_json()


def test_linear_from_python_control():
    control = pytest.importorskip("control")
    sys = control.ss(A, B, np.eye(2), np.zeros((2, 1)))
    sc = selftrig.linear(sys, K, **linear_kwargs())
    assert sc.run().to_json() == selftrig.Scenario.from_toml(LINEAR_TOML).run().to_json()


def test_linear_with_an_uncertain_entry():
    a = selftrig.linear(
        [[0.0, 1.0], ["-a", 0.5]],
        B,
        K,
        parameters={"a": {"nominal": 2.0, "actual": 2.0, "range": [1.0, 3.0]}},
        **linear_kwargs(),
    )
    # With the actual value equal to the nominal one, the same loop as the numeric plant.
    res, ref = a.run().to_dict(), selftrig.Scenario.from_toml(LINEAR_TOML).run().to_dict()
    for s, r in zip(res["strategies"], ref["strategies"]):
        for x, y in zip(s["runs"], r["runs"]):
            assert abs(x["cost"] - y["cost"]) <= 1e-12 * y["cost"]


def test_linear_shape_errors():
    with pytest.raises(ValueError, match="shapes"):
        selftrig.linear(A, B, np.array([[1.0, 2.0, 3.0]]))


def test_to_control_labels_and_status():
    pytest.importorskip("control")
    res = selftrig.Scenario.from_toml(LINEAR_TOML).run(trajectories=True)
    d = res.to_control("periodic 50 ms", 0)
    assert list(d.state_labels) == ["x1", "x2"]
    assert d.success
    tr = res.trajectory("periodic 50 ms", 0)
    np.testing.assert_array_equal(d.time, tr.t_k)
    np.testing.assert_array_equal(np.asarray(d.states).T, tr.x_k)


def test_to_control_reports_a_diverged_run():
    pytest.importorskip("control")
    text = selftrig.Scenario.example("rigid-body").to_toml().replace("+ 3*x3^2", "- 3*x3^2")
    res = selftrig.Scenario.from_toml(text, name="printed.toml").run(trajectories=True)
    statuses = [r["status"] for r in res.to_dict()["strategies"][0]["runs"]]
    run = statuses.index("diverged")
    d = res.to_control("continuous", run)
    assert not d.success
    assert d.message.startswith("diverged")


def petc_dict(q):
    """A linear loop (A = [[0, 1], [-2, 3]], u = -2.5 x1 - 4 x2) with two PETC strategies:
    the relative rule c = 0.3 and ``Q`` (a numpy array) for the rule ``z' Q z > 0``."""
    return {
        "name": "petc",
        "model": {"states": ["x1", "x2"], "inputs": ["u"], "dynamics": ["x2", "-2*x1 + 3*x2 + u"]},
        "controller": {"law": ["-2.5*x1 - 4*x2"]},
        "simulation": {"horizon": 4.0},
        "initial_conditions": {"points": np.array([[1.0, 0.0], [0.3, -0.5]])},
        "strategy": [
            {"name": "relative", "kind": "petc", "period": 0.05, "heartbeat": 20, "rule": "relative", "c": 0.3},
            {"name": "quadratic", "kind": "petc", "period": 0.05, "heartbeat": 20, "rule": "quadratic", "Q": q},
        ],
    }


def test_petc_from_python_with_a_numpy_q():
    """A PETC strategy built from a dict with ``Q`` as a numpy array runs from Python: every
    interval is a whole number of periods from 1 to the heartbeat, and the ``Q`` of the
    relative rule, ``|x_k - x|^2 - c^2 |x|^2`` over ``z = [x; x_k]``, samples at the same
    instants as the relative rule itself (to 1e-12 s)."""
    c2 = 0.3**2
    eye = np.eye(2)
    q = np.block([[(1 - c2) * eye, -eye], [-eye, eye]])
    res = selftrig.Scenario.from_dict(petc_dict(q)).run(trajectories=True, threads=1)
    for run in range(2):
        rel, quad = res.trajectory("relative", run), res.trajectory("quadratic", run)
        gaps = np.diff(rel.t_k) / 0.05
        assert len(gaps) > 3
        np.testing.assert_allclose(gaps, np.round(gaps), atol=1e-9)
        assert gaps.min() >= 1 - 1e-9 and gaps.max() <= 20 + 1e-9
        assert len(set(np.round(gaps))) > 1, "the rule, not only the heartbeat, decides"
        np.testing.assert_allclose(quad.t_k, rel.t_k, rtol=0, atol=1e-12)
