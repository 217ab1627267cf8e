"""``Scenario.certify`` and ``Scenario.certify_timing``: the documents of ``selftrig certify
--format json`` (with and without ``--timing``), the same text reports, and the same refusals."""

import json

import pytest

import selftrig

# x' = -x + u, u = -x_k: from x_k the deviation is x_k (1 - e^{-t}) exactly. A homogeneous
# sampler with tau_star = 0.05 keeps |x_k - x| <= 0.5 |x| (ratio 0.1 at most, proved); a
# Lebesgue event rule with delta = 0.1 fires at ln(1/(1 - 0.1/|x_k|)) for |x_k| > 0.1.
LOOP = """
name = "scalar"
[model]
states = ["x"]
inputs = ["u"]
dynamics = ["-x + u"]
[controller]
law = ["-x"]
[simulation]
horizon = 1.0
[initial_conditions]
points = [[0.5]]
[[strategy]]
name = "h"
kind = "homogeneous"
alpha = 0.0
tau_star = 0.05
rule = "relative"
c = 0.5
[[strategy]]
name = "ev"
kind = "event"
rule = "lebesgue"
delta = 0.1
"""


def without_seconds(doc):
    """The document without the wall-clock times (which differ from run to run)."""
    if isinstance(doc, dict):
        return {k: without_seconds(v) for k, v in doc.items() if k != "seconds"}
    if isinstance(doc, list):
        return [without_seconds(v) for v in doc]
    return doc


def test_certify_equals_cli(cli, tmp_path):
    f = tmp_path / "loop.toml"
    f.write_text(LOOP)
    sc = selftrig.Scenario.load(f)
    code, out, err = cli("certify", str(f), "--radius", "1", "--strategy", "h", "--format", "json")
    assert code == 0, err
    got = sc.certify(radius=1.0, strategy="h")
    assert isinstance(got, selftrig.CertifyReport) and got.all_proved is True
    text = got.text
    assert without_seconds(got.to_dict()) == without_seconds(json.loads(out))
    s = got.strategies[0]
    assert s["verdict"] == "proved"
    # The exact worst ratio is 1 - e^{-0.05} over 0.5 e^{-0.05}, 0.1025; the bound is above it.
    assert 0.1025 <= s["worst_ratio"] < 1.0
    code, table, _ = cli("certify", str(f), "--radius", "1", "--strategy", "h")
    assert text.splitlines()[0] == table.splitlines()[0] and "PROVED" in text


def test_certify_timing_equals_cli(cli, tmp_path):
    f = tmp_path / "loop.toml"
    f.write_text(LOOP)
    sc = selftrig.Scenario.load(f)
    args = ("--timing", "--radius", "1", "--strategy", "ev", "--bisections", "3", "--format", "json")
    code, out, err = cli("certify", str(f), *args)
    assert code == 0, err
    got = sc.certify_timing(radius=1.0, strategy="ev", bisections=3)
    assert isinstance(got, selftrig.TimingReport)
    text = got.text
    assert without_seconds(got.to_dict()) == without_seconds(json.loads(out))
    assert text.startswith("certify --timing `scalar`: rule |x_k - x| <= 0.1")
    for r in got.timing["regions"]:
        far = max(abs(r["lower"][0]), abs(r["upper"][0]))
        if far > 0.1:
            # The exact event time from the farthest x_k of the box bounds tau_lo above.
            import math

            assert r["tau_lo"] <= math.log(1.0 / (1.0 - 0.1 / far)) + 1e-12, r


def test_certify_refusals_are_the_clis(cli, tmp_path):
    f = tmp_path / "loop.toml"
    f.write_text(LOOP)
    sc = selftrig.Scenario.load(f)
    code, _, err = cli("certify", str(f), "--timing", "--radius", "1")
    assert code == 1
    with pytest.raises(selftrig.SelftrigError) as e:
        sc.certify_timing(radius=1.0)
    assert str(e.value) in err
    with pytest.raises(ValueError, match="threads must be a positive integer or None"):
        sc.certify(radius=1.0, threads=0)
    with pytest.raises(selftrig.SelftrigError, match="radius"):
        sc.certify(radius=-1.0)
    with pytest.raises(TypeError, match="seconds"):
        sc.certify(radius=1.0, delay=True)


def test_certify_on_a_box_equals_cli(cli, tmp_path):
    f = tmp_path / "loop.toml"
    f.write_text(LOOP)
    sc = selftrig.Scenario.load(f)
    code, out, err = cli("certify", str(f), "--lower=0.2", "--upper=1", "--strategy", "h", "--format", "json")
    assert code == 0, err
    got = sc.certify(lower=[0.2], upper=[1.0], strategy="h")
    assert without_seconds(got.to_dict()) == without_seconds(json.loads(out))
    assert (got.radius, got.lower, got.upper) == (None, [0.2], [1.0])
    assert got.all_proved and got.text.startswith("certify `scalar`: every x_k in the box [0.2, 1],")
    assert got.strategies[0]["origin"] == "the box does not hold x_k = 0: no box is at the origin"


def test_certify_timing_grid_equals_cli(cli, tmp_path):
    f = tmp_path / "loop.toml"
    f.write_text(LOOP)
    sc = selftrig.Scenario.load(f)
    args = ("--timing", "--lower=-1", "--upper=1", "--grid", "4", "--strategy", "ev", "--format", "json")
    code, out, err = cli("certify", str(f), *args)
    assert code == 0, err
    got = sc.certify_timing(lower=[-1.0], upper=[1.0], grid=[4], strategy="ev")
    assert without_seconds(got.to_dict()) == without_seconds(json.loads(out))
    assert got.grid == [4] and got.radius is None
    cells = [(r["lower"], r["upper"]) for r in got.timing["regions"]]
    assert cells == [([-1.0], [-0.5]), ([-0.5], [0.0]), ([0.0], [0.5]), ([0.5], [1.0])]
    for r in got.timing["regions"]:
        assert r["tau_hi"] is None or r["tau_lo"] <= r["tau_hi"]


def test_bad_boxes_and_grids_are_the_clis_refusals(cli, tmp_path):
    f = tmp_path / "loop.toml"
    f.write_text(LOOP)
    sc = selftrig.Scenario.load(f)
    code, _, err = cli("certify", str(f), "--lower=1", "--upper=0.5")
    assert code == 1
    with pytest.raises(selftrig.SelftrigError) as e:
        sc.certify(lower=[1.0], upper=[0.5])
    message = err.strip().removeprefix("error: ").replace("--", "")
    assert str(e.value).endswith(message) and "state `x` (coordinate 1)" in message
    cases = [
        (dict(lower=[0.0, 0.0], upper=[1.0, 1.0]), "lower: 2 values, expected 1"),
        (dict(lower=[0.0], upper=[float("nan")]), "upper: the value for state `x` (coordinate 1) is NaN"),
        (dict(lower=[0.0]), "lower: the box lower <= x_k <= upper needs both corners; upper is missing"),
        (dict(radius=1.0, lower=[0.0], upper=[1.0]), "give either the radius"),
        (dict(), "give either the radius"),
    ]
    for kwargs, says in cases:
        with pytest.raises(selftrig.SelftrigError, match=None) as e:
            sc.certify(strategy="h", **kwargs)
        assert says in str(e.value), (kwargs, str(e.value))
    timing = [
        (dict(radius=1.0, grid=[2]), "grid: a grid of cells needs a box region"),
        (dict(lower=[0.0], upper=[1.0], grid=[0]), "grid: the count for state `x` (coordinate 1) is 0"),
        (dict(lower=[0.0], upper=[1.0], grid=[-1]), "grid: the count for state `x` (coordinate 1) is -1"),
        (dict(lower=[0.0], upper=[1.0], grid=[100_000]), "grid: 100000 cells, more than the limit of 65536"),
    ]
    for kwargs, says in timing:
        with pytest.raises(selftrig.SelftrigError) as e:
            sc.certify_timing(strategy="ev", **kwargs)
        assert says in str(e.value), (kwargs, str(e.value))
    with pytest.raises(TypeError):
        sc.certify(lower=[True], upper=[1.0])
