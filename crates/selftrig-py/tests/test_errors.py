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
    with pytest.raises(FileNotFoundError, match="cannot read does/not/exist.toml") as info:
        selftrig.Scenario.load("does/not/exist.toml")
    assert info.value.filename == "does/not/exist.toml"
    with pytest.raises(ValueError, match="rigid-body"):
        selftrig.Scenario.example("nope")


def test_a_panic_becomes_selftrig_error():
    with pytest.raises(selftrig.SelftrigError, match="deliberate panic"):
        selftrig._selftrig._panic_for_test()


def test_bad_threads_are_value_errors_everywhere():
    sc = selftrig.Scenario.example("rigid-body")
    calls = [
        lambda t: sc.run(threads=t),
        lambda t: sc.verify(threads=t),
        lambda t: sc.certify(radius=1.0, threads=t),
        lambda t: sc.certify_timing(radius=1.0, threads=t),
        lambda t: sc.run_shard(1, 2, threads=t),
        lambda t: selftrig.reproduce(threads=t),
    ]
    for call in calls:
        for bad in (0, -1, True, 1.5):
            with pytest.raises(ValueError, match="threads must be a positive integer or None"):
                call(bad)
    # The native functions refuse 0 the same way when called directly.
    with pytest.raises(ValueError, match="threads must be a positive integer or None, got 0"):
        selftrig._selftrig.verify_doc(sc._text, sc._file, 1, 1, 1, 0)


def test_the_exception_hierarchy():
    assert issubclass(selftrig.ScenarioError, selftrig.SelftrigError)
    assert issubclass(selftrig.ScenarioError, ValueError)
    assert selftrig.ScenarioError.__module__ == "selftrig"
    with pytest.raises(selftrig.SelftrigError) as info:
        selftrig.Scenario.from_toml("name = 1", "bad.toml")
    assert isinstance(info.value, selftrig.ScenarioError) and info.value.file == "bad.toml"
    import pickle

    again = pickle.loads(pickle.dumps(info.value))
    assert type(again) is selftrig.ScenarioError and str(again) == str(info.value)


# ------------------------------------------------------------------ errors about Python data

A2 = [[0.0, 1.0], [-2.0, -0.5]]
B2 = [[0.0], [1.0]]
K2 = [[1.0, 1.0]]


@pytest.mark.parametrize(
    "where, value, says",
    [("A", (1, 0), "NaN"), ("B", (0, 0), "inf"), ("K", (0, 1), "-inf")],
)
def test_linear_names_a_non_finite_entry(where, value, says):
    """A NaN or infinite entry of linear(A, B, K) is named by its argument and index, as
    ScenarioError, without a line of the TOML text linear generates."""
    import numpy as np

    mats = {"A": np.array(A2), "B": np.array(B2), "K": np.array(K2)}
    mats[where][value] = {"NaN": np.nan, "inf": np.inf, "-inf": -np.inf}[says]
    key = f"{where}[{value[0]}][{value[1]}]"
    with pytest.raises(selftrig.ScenarioError) as info:
        selftrig.linear(mats["A"], mats["B"], mats["K"])
    e = info.value
    assert isinstance(e, ValueError)
    assert str(e).startswith(f"selftrig.linear: {key} is {says}: every entry of {where} must be")
    assert (e.key, e.line, e.column, e.file) == (key, None, None, "selftrig.linear")
    assert "toml" not in str(e)


def test_linear_names_a_non_finite_disturbance_column():
    with pytest.raises(selftrig.ScenarioError, match=r"disturbance_inputs\['w'\]\[1\] is NaN"):
        selftrig.linear(A2, B2, K2, disturbance_inputs={"w": [0.0, float("nan")]})


def rigid_body_dict():
    return {
        "name": "rb",
        "model": {"states": ["x1", "x2", "x3"], "inputs": ["u1", "u2"], "dynamics": ["u1", "u2", "x1*x2"]},
        "controller": {"law": ["-x1*x2 - 2*x2*x3 - x1 - x3", "2*x1*x2*x3 + 3*x3^2 - x2"]},
        "simulation": {"horizon": 1.0},
        "initial_conditions": {"points": [[0.5, 0.1, -0.2]]},
        "strategy": [{"kind": "continuous"}, {"kind": "periodic", "period": 0.1}],
    }


def test_from_dict_errors_name_the_key_of_the_dict():
    """Errors of from_dict name the key path in the dict, with no line or column of the TOML
    text it generates: a bad value, an unknown key, a NaN expression, a TOML type error."""
    cases = []
    d = rigid_body_dict()
    d["simulation"]["horizon"] = float("nan")
    cases.append((d, "simulation.horizon", None))
    d = rigid_body_dict()
    d["strategy"][1]["period"] = -1.0
    cases.append((d, "strategy[1].period", None))
    d = rigid_body_dict()
    d["simulation"]["speed"] = 2.0
    cases.append((d, "simulation.speed", "unknown field `speed`"))
    d = rigid_body_dict()
    d["model"]["dynamics"][2] = float("nan")
    cases.append((d, "model.dynamics[2]", "is NaN: an expression must be finite"))
    d = rigid_body_dict()
    d["simulation"]["max_steps"] = 2**64
    cases.append((d, "simulation.max_steps", f"integer {2**64} is out of range: at most {2**63 - 1}"))
    d = rigid_body_dict()
    d["model"]["dynamics"][1] = "u2 +"
    cases.append((d, "model.dynamics[1]", "unexpected end of expression"))
    d = rigid_body_dict()
    d["simulation"] = {"rtol": 1e-8}
    cases.append((d, "simulation", "missing field `horizon`"))
    d = rigid_body_dict()
    del d["name"], d["model"]["states"]
    cases.append((d, "model", "missing field `states`"))
    d = rigid_body_dict()
    del d["simulation"]
    cases.append((d, "", "missing field `simulation`"))
    for doc, key, says in cases:
        with pytest.raises(selftrig.ScenarioError) as info:
            selftrig.Scenario.from_dict(doc, name="mine")
        e = info.value
        assert (e.file, e.key, e.line, e.column) == ("mine", key, None, None), str(e)
        assert str(e).startswith(f"mine: `{key}`: " if key else "mine: "), str(e)
        if says is not None:
            assert says in e.message, str(e)
    # Valid, it is built as before.
    assert selftrig.Scenario.from_dict(rigid_body_dict()).strategies == ["continuous", "periodic"]
