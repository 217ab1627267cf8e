"""design, tune, verify, check and reproduce: the same documents as the command line's JSON."""

import io
import json
import math

import pytest

import selftrig

RB = "examples/rigid-body-robustness.toml"
KINDS = "crates/selftrig-cli/tests/golden/kinds.toml"


def test_design_equals_cli(cli_json):
    sc = selftrig.Scenario.load(RB)
    assert sc.design(radius=5).to_dict() == cli_json("design", RB, "--radius", "5", "--format", "json")
    k = selftrig.Scenario.load(KINDS)
    assert k.design(radius=1, seed=3).to_dict() == cli_json("design", KINDS, "--radius", "1", "--seed", "3", "--format", "json")


def test_tune_equals_cli(cli_json):
    sc = selftrig.Scenario.load(RB)
    got = sc.tune(delta=2.8, h_max=0.2116, nu0=0.42, M1=1.0)
    assert isinstance(got, selftrig.TuneReport) and got.nu[1] == got.L
    assert got.to_dict() == cli_json("tune", RB, "--delta", "2.8", "--h-max", "0.2116", "--nu0", "0.42", "--M1", "1", "--format", "json")
    k = selftrig.Scenario.load(KINDS)
    got = k.tune(delta=1.0, h_max=0.1, radius=1.0, strategy="robust")
    want = cli_json("tune", KINDS, "--delta", "1.0", "--h-max", "0.1", "--radius", "1", "--strategy", "robust", "--format", "json")
    assert got.to_dict() == want


def test_design_delays_equal_cli(cli_json, tmp_path):
    # Table 1's tuning with M1 = 1 given, so that the delay-aware rule holds at D = 0.
    f = tmp_path / "table1.toml"
    f.write_text(open(RB).read().replace("delta = 2.8\n", "delta = 2.8\nM1 = 1.0\n"))
    sc = selftrig.Scenario.load(f)
    got = sc.design(radius=1.5, d_max=True)
    assert got.to_dict() == cli_json("design", str(f), "--radius", "1.5", "--d-max", "--format", "json")
    network = got.strategies["robust self-triggered"]["network"]
    # The stale forcing: delta, or that of the input before the first packet (zero here).
    sigma = max(2.8, network["initial_forcing"])
    # Set at r = 0: D = ln(1 + delta/(sigma E(0)))/L with E(0) = 1 + nu0/nu3 (1e-9 relative).
    assert network["d_max"] == pytest.approx(math.log1p(2.8 / (sigma * (1.0 + 0.42e6))) / 61.1945, rel=1e-9)
    at = sc.design(radius=1.5, delay=1e-7, losses=0)
    assert at.to_dict() == cli_json("design", str(f), "--radius", "1.5", "--delay", "1e-7", "--format", "json")
    got = sc.tune(delta=2.8, h_max=0.01, nu0=0.42, M1=1.0, radius=1.5, delay=1e-4)
    want = cli_json("tune", str(f), "--delta", "2.8", "--h-max", "0.01", "--nu0", "0.42", "--M1", "1", "--radius", "1.5", "--delay", "1e-4", "--format", "json")
    assert got.to_dict() == want and got.network is not None
    # A scenario with a [network] is reported at its bounds without asking.
    net = selftrig.Scenario.load("examples/rigid-body-network.toml").design(radius=1.5)
    assert "network" in net.strategies["robust self-triggered"]


def test_design_delay_errors_are_selftrig_errors():
    with pytest.raises(selftrig.SelftrigError, match="delay"):
        selftrig.Scenario.load(RB).design(radius=1.5, delay=-1.0)
    with pytest.raises(TypeError, match="d_max=True"):
        selftrig.Scenario.load(RB).design(radius=1.5, delay=True)


def test_tune_errors_are_selftrig_errors():
    with pytest.raises(selftrig.SelftrigError, match="h_max"):
        selftrig.Scenario.load(KINDS).tune(delta=1.0, h_max=0.3, radius=1.0, strategy="robust")


def test_verify_equals_cli(cli):
    import json

    sc = selftrig.Scenario.load(RB)
    got = sc.verify()
    code, out, _ = cli("verify", RB, "--format", "json", "--quiet")
    assert got.to_dict() == json.loads(out)
    assert got.ok is (code == 0)
    assert code == 1  # the nominal self-triggered sampler fails away from eta = 1


def test_check_text_equals_cli(cli):
    sc = selftrig.Scenario.load(KINDS)
    code, out, _ = cli("check", KINDS)
    assert code == 0
    c = sc.check()
    assert c.text == out
    assert [s["kind"] for s in c.strategies][:3] == ["continuous", "periodic", "event"]


def test_reproduce_equals_cli(cli, tmp_path):
    d1, d2 = tmp_path / "py", tmp_path / "cli"
    r = selftrig.reproduce(out=d1)
    code, _, err = cli("reproduce", "--out", str(d2), "--quiet")
    assert code == 0, err
    names = sorted(p.name for p in d2.iterdir())
    assert sorted(p.name for p in d1.iterdir()) == names
    for n in names:
        assert (d1 / n).read_bytes() == (d2 / n).read_bytes(), n
    assert r["table1"]["csv"] == (d2 / "table1.csv").read_text()
    pd = pytest.importorskip("pandas")
    t1 = pd.read_csv(io.StringIO(r["table1"]["csv"]))
    assert len(t1) == 8  # the paper's seven columns and the certified table


PETC_LOOP = """
name = "petc-loop"
[model]
states = ["x1", "x2"]
inputs = ["u"]
dynamics = ["x2", "-2*x1 + 3*x2 + u"]
[controller]
law = ["-2.5*x1 - 4*x2"]
[simulation]
horizon = 5.0
[initial_conditions]
points = [[1.0, 0.0]]
[[strategy]]
name = "petc"
kind = "petc"
period = 0.05
heartbeat = 20
rule = "relative"
c = 0.3
[[strategy]]
name = "periodic"
kind = "periodic"
period = 0.05
"""


def test_traffic_equals_cli(cli, tmp_path):
    """``Scenario.traffic`` is the document of ``selftrig traffic --format json``, and a
    refusal raises ``SelftrigError`` with the command line's message."""
    f = tmp_path / "loop.toml"
    f.write_text(PETC_LOOP)
    sc = selftrig.Scenario.load(f)
    for depth in (1, 2):
        code, out, err = cli("traffic", str(f), "--strategy", "petc", "--depth", str(depth), "--format", "json")
        assert code in (0, 1), err
        doc = sc.traffic("petc", depth=depth)
        assert doc.to_dict() == json.loads(out)
        assert (code == 0) == (doc.undecided == [])
        assert {r["status"] for r in doc.regions} >= {"reachable", "unreachable"}
    code, _, err = cli("traffic", str(f), "--strategy", "periodic")
    assert code == 1
    with pytest.raises(selftrig.SelftrigError) as e:
        sc.traffic("periodic")
    assert str(e.value).split(": ", 1)[1] in err
    with pytest.raises(ValueError, match="depth must be at least 1"):
        sc.traffic("petc", depth=0)


def test_timing_traffic_equals_cli(cli, tmp_path):
    """``Scenario.traffic(kind="timing", radius=...)`` is the document of ``selftrig traffic
    --kind timing --radius R --format json``: cells with certified windows that the
    simulator's interval from each witness lies in; a missing radius and a bad kind are
    refused."""
    f = tmp_path / "loop.toml"
    f.write_text(PETC_LOOP)
    sc = selftrig.Scenario.load(f)
    code, out, err = cli("traffic", str(f), "--strategy", "petc", "--kind", "timing", "--radius", "1", "--bisections", "2", "--format", "json")
    assert code in (0, 1), err
    doc = sc.traffic("petc", kind="timing", radius=1.0, bisections=2)
    assert doc.to_dict() == json.loads(out)
    assert doc.kind == "timing" and doc.time_unit == 0.05 and len(doc.regions) == 16
    for c in doc.regions:
        lo, hi = c["window"]
        assert c["units"][1] == 20 and lo <= c["witness"]["tau"] <= hi + 1e-9, c
    with pytest.raises(selftrig.SelftrigError, match="needs the radius"):
        sc.traffic("petc", kind="timing")
    with pytest.raises(ValueError, match="kind must be"):
        sc.traffic("petc", kind="regions")
    # The exports are the command line's, byte for byte; the XML parses.
    import xml.etree.ElementTree as ET

    for fmt in ("uppaal", "dot", "text"):
        code, out, err = cli("traffic", str(f), "--strategy", "petc", "--kind", "timing", "--radius", "1", "--bisections", "2", "--format", fmt)
        assert sc.traffic_export("petc", format=fmt, kind="timing", radius=1.0, bisections=2) == out
    nta = ET.fromstring(sc.traffic_export("petc", kind="timing", radius=1.0, bisections=2).split("\n", 2)[2])
    assert nta.tag == "nta" and nta.find("template/name").text == "Traffic"
    with pytest.raises(ValueError, match="format must be"):
        sc.traffic_export("petc", format="xml")
