"""``Scenario.design_global``, ``Scenario.lyapunov`` and ``Results.plot``: the command line's
``design --global``, ``lyapunov`` and ``run --figures``; and the typed documents, whose fields
are the command line's JSON keys."""

import dataclasses
import json
import math
import re

import pytest

import selftrig
from selftrig import _selftrig

RB = "examples/rigid-body-robustness.toml"

# x' = u, u = -2 x: L = L_fu L_kappa,x = 1 * 2 on every ball.
SCALAR = """
name = "scalar"
[model]
states = ["x"]
inputs = ["u"]
dynamics = ["u"]
[controller]
law = ["-2*x"]
[simulation]
horizon = 2.0
[initial_conditions]
points = [[1.0], [-0.5]]
[[strategy]]
name = "continuous"
kind = "continuous"
[[strategy]]
name = "periodic"
kind = "periodic"
period = 0.1
[[strategy]]
name = "ev"
kind = "event"
rule = "lebesgue"
delta = 0.1
"""


@pytest.fixture
def scalar(tmp_path):
    f = tmp_path / "scalar.toml"
    f.write_text(SCALAR)
    return f


def test_design_global_equals_cli(cli_json, scalar):
    sc = selftrig.Scenario.load(RB)
    got = sc.design_global(radius_max=2.0, grid=2)
    assert isinstance(got, selftrig.GlobalReport)
    # delta is the file's robust strategy's (2.8), as the command line takes it.
    assert got.to_dict() == cli_json("design", RB, "--global", "--radius-max", "2", "--grid", "2", "--format", "json")
    assert got.delta == 2.8 and [c["r"] for c in got.cells] == [1.0, 2.0]
    got = selftrig.Scenario.load(scalar).design_global(radii=[0.5, 1.0], delta=0.5, tol=0.01)
    want = cli_json("design", str(scalar), "--global", "--radii", "0.5,1", "--delta", "0.5", "--tol", "0.01", "--format", "json")
    assert got.to_dict() == want
    # Closed form: L = 2 on every ball, so rho = r + delta / 2 and Lhat = 2 (a rigorous bound).
    for c in got.cells:
        assert c["rho"] == pytest.approx(c["r"] + 0.25, rel=1e-12)
        assert 2.0 <= c["l_upper"] <= 2.0 * 1.01
    assert got.lhat(0.7) == got.cells[1]["l_upper"] and got.lhat(1.5) is None


def test_design_global_refusals(cli, scalar):
    sc = selftrig.Scenario.load(scalar)
    code, _, err = cli("design", str(scalar), "--global", "--radius-max", "1")
    assert code == 1
    with pytest.raises(selftrig.SelftrigError) as e:
        sc.design_global(radius_max=1.0)
    assert str(e.value) in err and "delta" in str(e.value)
    with pytest.raises(selftrig.SelftrigError, match="grid of radii"):
        sc.design_global(delta=0.5)
    with pytest.raises(selftrig.SelftrigError, match="increasing"):
        sc.design_global(radii=[1.0, 0.5], delta=0.5)
    with pytest.raises(ValueError, match="not both"):
        sc.design_global(radii=[1.0], radius_max=2.0, delta=0.5)
    with pytest.raises(ValueError, match="grid must be"):
        sc.design_global(radius_max=1.0, grid=0, delta=0.5)


LINEAR = """
name = "linear"
[model]
states = ["x1", "x2"]
inputs = ["u"]
dynamics = ["x2", "-x1 - x2 + u"]
[controller]
law = ["-x1"]
[simulation]
horizon = 5.0
[initial_conditions]
points = [[1.0, 0.0]]
[[strategy]]
name = "continuous"
kind = "continuous"
"""


def without_seconds(doc):
    """The document without the wall-clock times (``seconds``, ``solve_time``, ...)."""
    if isinstance(doc, dict):
        return {k: without_seconds(v) for k, v in doc.items() if k != "seconds" and not k.endswith("_time")}
    if isinstance(doc, list):
        return [without_seconds(v) for v in doc]
    return doc


def test_lyapunov_equals_cli_or_says_how_to_build_it(cli, tmp_path):
    f = tmp_path / "linear.toml"
    f.write_text(LINEAR)
    sc = selftrig.Scenario.load(f)
    if not _selftrig.HAS_SOS:
        with pytest.raises(selftrig.SelftrigError) as e:
            sc.lyapunov(radius=2.0, degree=2)
        assert "without the cargo feature `sos`" in str(e.value)
        assert 'MATURIN_PEP517_ARGS="--features sos" pip install ./crates/selftrig-py' in str(e.value)
        return
    code, out, err = cli("lyapunov", str(f), "--radius", "2", "--degree", "2", "--format", "json")
    if "no SOS solver" in err:
        pytest.skip("the selftrig binary was built without the sos feature")
    assert code == 0, err
    got = sc.lyapunov(radius=2.0, degree=2)
    assert isinstance(got, selftrig.LyapunovReport) and got.certified and got.status == "certified"
    assert without_seconds(got.to_dict()) == without_seconds(json.loads(out))
    # M1 = sqrt(c2 / c1) >= 1, and V is a quadratic form in x1, x2.
    assert got.M1 == pytest.approx(math.sqrt(got.c2 / got.c1), rel=1e-9) and got.M1 >= 1.0
    assert all(sum(t["exponents"]) == 2 for t in got.V)
    _, table, _ = cli("lyapunov", str(f), "--radius", "2", "--degree", "2")
    assert got.text.splitlines()[0] == table.splitlines()[0]


def test_lyapunov_refusals_need_no_solver(cli, tmp_path):
    f = tmp_path / "sin.toml"
    f.write_text(LINEAR.replace('"-x1 - x2 + u"', '"-sin(x1) - x2 + u"'))
    sc = selftrig.Scenario.load(f)
    code, _, err = cli("lyapunov", str(f), "--radius", "1")
    assert code == 1
    with pytest.raises(selftrig.SelftrigError) as e:
        sc.lyapunov(radius=1.0)
    assert str(e.value) in err and "`model.dynamics[1]`" in str(e.value)
    with pytest.raises(selftrig.SelftrigError, match="radius must be a positive finite number, got -1"):
        sc.lyapunov(radius=-1.0)
    with pytest.raises(selftrig.SelftrigError, match="degree must be even and at least 2, got 3"):
        sc.lyapunov(radius=1.0, degree=3)


def svg_texts(path):
    """The text elements of an SVG file (titles, labels, legend entries), unescaped."""
    import html

    return [html.unescape(t) for t in re.findall(r"<text[^>]*>([^<]*)</text>", path.read_text())]


def test_plot_draws_the_clis_figures(cli, scalar, tmp_path):
    matplotlib = pytest.importorskip("matplotlib")
    out = tmp_path / "out"
    code, _, err = cli("run", str(scalar), "--out", str(out), "--figures", "--figure-runs", "2", "--quiet")
    assert code == 0, err
    res = selftrig.Scenario.load(scalar).run()
    figs = res.plot(runs=2)
    # The command line's figures, in its order (run by run, then the summary).
    assert sorted(figs) == sorted(p.stem for p in out.glob("*.svg"))
    assert list(figs) == ["figure-response-000", "figure-intervals-000", "figure-response-001", "figure-intervals-001", "figure-summary"]
    for stem, fig in figs.items():
        assert isinstance(fig, matplotlib.figure.Figure)
        texts = svg_texts(out / f"{stem}.svg")
        assert fig.get_suptitle() in texts, stem
        for ax in fig.axes:
            if ax.get_visible():
                assert ax.get_title() in texts and ax.get_xlabel() in texts and ax.get_ylabel() in texts
                assert [t.get_text() for t in ax.get_legend().get_texts()] == [t for t in texts if t in {l.get_label() for l in ax.lines}]
    # The response is the dense grid of the run (step horizon / 2000): x(t) = x0 e^{-2t} for
    # continuous control, and the intervals of the periodic sampler are 100 ms.
    dense = selftrig.Scenario.load(scalar).run(dt=2.0 / 2000)
    (ax,) = figs["figure-response-001"].axes
    line = {l.get_label(): l for l in ax.lines}["continuous"]
    t, x = line.get_xdata(), line.get_ydata()
    assert list(t) == list(dense.trajectory("continuous", 1).t)
    assert max(abs(xi + 0.5 * math.exp(-2 * ti)) for ti, xi in zip(t, x)) < 1e-6
    (ax,) = figs["figure-intervals-000"].axes
    steps = {l.get_label(): l for l in ax.lines}["periodic"]
    assert ax.get_yscale() == "log" and all(abs(y - 100.0) < 1e-9 for y in steps.get_ydata())


def test_plot_refusals(scalar):
    res = selftrig.Scenario.load(scalar).run()
    with pytest.raises(ValueError, match="runs must be an integer from 1 to 100"):
        res.plot(runs=0)
    with pytest.raises(ValueError, match="dt must be a positive"):
        res.plot(dt=-1.0)


def test_plot_without_matplotlib_says_so(scalar, monkeypatch):
    import builtins

    real = builtins.__import__

    def no_matplotlib(name, *args, **kwargs):
        if name.startswith("matplotlib"):
            raise ImportError("no matplotlib")
        return real(name, *args, **kwargs)

    res = selftrig.Scenario.load(scalar).run()
    monkeypatch.setattr(builtins, "__import__", no_matplotlib)
    with pytest.raises(ImportError, match="Results.plot needs matplotlib.*pip install matplotlib"):
        res.plot()


def test_documents_have_a_field_per_key_of_the_clis_json(cli, tmp_path, scalar):
    """Every key of each document is a field (``from_dict`` refuses one that is not), and
    ``to_dict`` gives the document back."""
    rb = selftrig.Scenario.load(RB)
    docs = [
        (rb.design(radius=1.0), ("design", RB, "--radius", "1")),
        (rb.tune(delta=2.8, h_max=0.2116, nu0=0.42, M1=1.0), ("tune", RB, "--delta", "2.8", "--h-max", "0.2116", "--nu0", "0.42", "--M1", "1")),
        (selftrig.Scenario.load(scalar).verify(samples=1, paths=1), ("verify", str(scalar), "--samples", "1", "--paths", "1", "--quiet")),
    ]
    for got, args in docs:
        code, out, err = cli(*args, "--format", "json")
        doc = json.loads(out)
        names = {f.name for f in dataclasses.fields(got) if not f.metadata.get("extra")} - {"_doc"}
        assert set(doc) <= names, (args[0], set(doc) - names)
        again = type(got).from_dict(doc)
        assert again.to_dict() == doc == got.to_dict()
        assert dataclasses.asdict(again).keys() >= set(doc)
    with pytest.raises(TypeError, match="not fields: extra"):
        selftrig.VerifyReport.from_dict({"ok": True, "scenario": "s", "strategies": [], "extra": 1})
    with pytest.raises(dataclasses.FrozenInstanceError):
        docs[0][0].radius = 2.0  # type: ignore[misc]
