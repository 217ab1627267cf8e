"""Scenario.tune_global and Scenario.codegen against the command line: the same documents
and text, and the same files byte for byte."""

import json

import pytest

import selftrig

RB = "examples/rigid-body.toml"


def test_tune_global_equals_cli(cli):
    sc = selftrig.Scenario.load(RB)
    got = sc.tune_global(delta=2.8, h_max=0.2, radius_max=2.0, grid=2)
    assert isinstance(got, selftrig.TuneGlobalReport)
    code, out, err = cli("tune", RB, "--global", "--delta", "2.8", "--h-max", "0.2", "--radius-max", "2", "--grid", "2", "--format", "json")
    assert code == 0, err
    assert got.to_dict() == json.loads(out)
    code, text, err = cli("tune", RB, "--global", "--delta", "2.8", "--h-max", "0.2", "--radius-max", "2", "--grid", "2")
    assert code == 0, err
    assert got.text == text
    # The rule (15) holds at both ends of every cell, and the text quotes the block.
    assert all(max(c["rule"]) <= 2.8 for c in got.tuning["cells"])
    assert got.strategy_block in got.text


def test_tune_global_refusals(cli):
    sc = selftrig.Scenario.load(RB)
    with pytest.raises(ValueError, match="not both"):
        sc.tune_global(delta=2.8, h_max=0.2, radii=[1.0], radius_max=2.0)
    code, _, err = cli("tune", RB, "--global", "--delta", "2.8", "--h-max", "0.2")
    assert code != 0
    with pytest.raises(selftrig.SelftrigError) as e:
        sc.tune_global(delta=2.8, h_max=0.2)
    assert str(e.value) in err


@pytest.mark.parametrize("lang,precision", [("c", "double"), ("c", "single"), ("rust", "double")])
def test_codegen_files_are_the_clis(cli, tmp_path, lang, precision):
    sc = selftrig.Scenario.load(RB)
    got = sc.codegen("robust self-triggered", lang=lang, precision=precision, prefix="rb", out=tmp_path / "py")
    code, out, err = cli("codegen", RB, "--strategy", "robust self-triggered", "--lang", lang, "--prefix", "rb", "--precision", precision, "--out", str(tmp_path / "cli"))
    assert code == 0, err
    names = sorted(p.name for p in (tmp_path / "cli").iterdir())
    assert sorted(got.files) == names
    for n in names:
        assert got.files[n] == (tmp_path / "cli" / n).read_text()
        assert (tmp_path / "py" / n).read_text() == got.files[n]
    if precision == "single":
        assert got.single_precision is not None and got.single_precision in out
    else:
        assert got.single_precision is None


def test_codegen_refusals(tmp_path):
    sc = selftrig.Scenario.load(RB)
    with pytest.raises(ValueError, match="lang"):
        sc.codegen("robust self-triggered", lang="fortran")
    with pytest.raises(ValueError, match="precision"):
        sc.codegen("robust self-triggered", precision="half")
    with pytest.raises(selftrig.SelftrigError, match="continuous"):
        sc.codegen("continuous", out=tmp_path / "none")
    assert not (tmp_path / "none").exists()
    with pytest.raises(FileNotFoundError):
        sc.codegen("robust self-triggered", certificate=tmp_path / "missing.json")
