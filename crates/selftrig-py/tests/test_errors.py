"""Errors: ScenarioError with file, key, line and column, as the command line prints them; no
panic reaches Python."""

import pytest

import selftrig


def broken_text():
    text = selftrig.Scenario.example("rigid-body").to_toml()
    return text.replace('dynamics = ["u1", "u2", "eta*x1*x2"]', 'dynamics = ["u1", "u2 +", "eta*x1*x2"]')


def test_scenario_error_attributes_match_the_cli(cli, tmp_path):
    text = broken_text()
    assert "u2 +" in text
    f = tmp_path / "broken.toml"
    f.write_text(text)
    with pytest.raises(selftrig.ScenarioError) as info:
        selftrig.Scenario.load(f)
    e = info.value
    assert isinstance(e, ValueError)
    assert e.file == str(f)
    assert e.key == "model.dynamics[1]"
    line = next(i for i, l in enumerate(text.splitlines(), 1) if "u2 +" in l)
    assert e.line == line
    assert e.column is not None and e.column > text.splitlines()[line - 1].index('"u2 +"')
    code, out, err = cli("check", str(f))
    assert code == 1 and out == ""
    assert err.strip() == f"error: {e}"


def test_from_toml_names_the_given_file():
    with pytest.raises(selftrig.ScenarioError) as info:
        selftrig.Scenario.from_toml("name = 1\n", name="mine.toml")
    assert info.value.file == "mine.toml"
    assert str(info.value).startswith("mine.toml")


def test_missing_file_and_unknown_example():
    with pytest.raises(selftrig.SelftrigError, match="cannot read"):
        selftrig.Scenario.load("does/not/exist.toml")
    with pytest.raises(ValueError, match="rigid-body"):
        selftrig.Scenario.example("nope")


def test_a_panic_becomes_selftrig_error():
    with pytest.raises(selftrig.SelftrigError, match="deliberate panic"):
        selftrig._selftrig._panic_for_test()


def test_bad_threads():
    with pytest.raises(selftrig.SelftrigError, match="threads"):
        selftrig.Scenario.example("rigid-body").run(threads=0)
