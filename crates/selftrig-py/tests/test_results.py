"""Results equal the command line's, exactly: the JSON document, the CSV files, the samples."""

import io

import numpy as np
import pytest

import selftrig


def test_rigid_body_document_equals_cli_json(cli_json):
    sc = selftrig.Scenario.example("rigid-body")
    assert sc.run().to_dict() == cli_json("run", "examples/rigid-body.toml", "--format", "json", "--quiet")


def test_disturbed_and_every_kind_equal_cli(cli_json):
    for path in ["examples/rigid-body-disturbed.toml", "crates/selftrig-cli/tests/golden/kinds.toml"]:
        res = selftrig.Scenario.load(path).run(threads=2)
        assert res.to_dict() == cli_json("run", path, "--format", "json", "--quiet"), path


def test_frames_have_the_csv_columns_and_values(cli, tmp_path):
    path = "crates/selftrig-cli/tests/golden/kinds.toml"
    code, _, err = cli("run", path, "--out", str(tmp_path), "--quiet")
    assert code == 0, err
    res = selftrig.Scenario.load(path).run()
    pd = pytest.importorskip("pandas")
    for frame, name in [(res.summary_frame(), "summary.csv"), (res.runs_frame(), "runs.csv")]:
        want = pd.read_csv(tmp_path / name, keep_default_na=False, na_values=[""])
        assert list(frame.columns) == list(want.columns)
        pd.testing.assert_frame_equal(frame, want)
        assert (tmp_path / name).read_text() == (res.summary_csv() if name == "summary.csv" else res.runs_csv())


def test_threads_do_not_change_results():
    sc = selftrig.Scenario.example("rigid-body-disturbed")
    assert sc.run(threads=1).to_json() == sc.run(threads=2).to_json()


def test_trajectory_equals_cli_trajectory_files(cli, tmp_path):
    path = "crates/selftrig-cli/tests/golden/kinds.toml"
    code, _, err = cli("run", path, "--out", str(tmp_path), "--trajectories", "--quiet")
    assert code == 0, err
    res = selftrig.Scenario.load(path).run(trajectories=True)
    tr = res.trajectory("event relative", 1)
    data = np.loadtxt(tmp_path / "trajectory-event-relative-001.csv", delimiter=",", skiprows=1)
    np.testing.assert_array_equal(tr.t_k, data[:, 0])
    np.testing.assert_array_equal(tr.x_k, data[:, 1:])
    np.testing.assert_array_equal(tr.intervals, np.diff(data[:, 0]))
    assert res.run("event relative", 1)["updates"] == len(tr.t_k)


def test_trajectory_needs_trajectories_and_valid_names():
    res = selftrig.Scenario.example("rigid-body").run()
    with pytest.raises(ValueError, match="trajectories=True"):
        res.trajectory(0, 0)
    res = selftrig.Scenario.example("rigid-body").run(trajectories=True)
    with pytest.raises(KeyError, match="no strategy named"):
        res.trajectory("nope", 0)
    with pytest.raises(IndexError):
        res.trajectory(0, 10_000)


def test_progress_bar_counts_every_run(capsys):
    pytest.importorskip("tqdm")
    sc = selftrig.Scenario.example("rigid-body")
    res = sc.run(progress=True)
    err = capsys.readouterr().err
    runs = len(sc.strategies) * len(sc.initial_conditions)
    assert f"{runs}/{runs}" in err
    assert len(res.strategies) == len(sc.strategies)



def test_summary_means_are_over_the_ok_runs():
    """With at most 1000 updates no robust run reaches the horizon: its means are NaN (None in
    the document), the counts say why; the other strategies' means are those of all runs."""
    pd = pytest.importorskip("pandas")
    text = selftrig.Scenario.example("rigid-body").to_toml()
    text = text.replace("count = 25", "count = 4").replace("atol = 1e-12\n", "atol = 1e-12\nmax_updates = 1000\n")
    res = selftrig.Scenario.from_toml(text, "capped.toml").run()
    frame = res.summary_frame().set_index("strategy")
    robust = frame.loc["robust self-triggered"]
    for key in ["cost_mean", "updates_mean", "mean_interval"]:
        assert pd.isna(robust[key]), key
    assert (robust["ok"], robust["runs"]) == (0, 4)
    assert not pd.isna(robust["max_interval"])
    cont = frame.loc["continuous"]
    runs = res.runs_frame()
    assert cont["ok"] == 4
    assert cont["cost_mean"] == pytest.approx(runs[runs.strategy == "continuous"].cost.mean(), rel=1e-12)
    doc = res.to_dict()["strategies"][2]
    assert doc["cost_mean"] is None and doc["mean_interval"] is None and doc["ok"] == 0
    # Each stopped run keeps its own entry: the time it ran and its mean interval over it.
    for r in doc["runs"]:
        assert r["status"] == "zeno" and r["t_end"] < 15.0
        assert r["mean_interval"] == pytest.approx(r["t_end"] / 1000, rel=1e-12)
        assert r["min_interval"] <= r["mean_interval"] <= r["max_interval"]


def test_results_with_several_cases_of_each_strategy():
    """The results of a `[sweep]`: one document entry (and one list of recorded runs) per
    strategy and parameter case, strategy by strategy, entries of the same name told apart by
    `case`. Built here from two runs of the rigid body at eta = 2 and eta = 8."""
    import json

    base = selftrig.Scenario.example("rigid-body").to_toml().replace("count = 25", "count = 3")
    etas = (2.0, 8.0)
    runs = [selftrig.Scenario.from_toml(base.replace("actual = 8.0", f"actual = {eta}")).run(trajectories=True) for eta in etas]
    docs = [r.to_dict() for r in runs]
    entries, samples = [], []
    for s in range(3):
        for c, eta in enumerate(etas):
            entries.append(dict(docs[c]["strategies"][s], parameters={"eta": eta}))
            samples.append(runs[c]._raw["samples"][s])
    raw = dict(runs[0]._raw, document=json.dumps({"scenario": "rigid-body", "strategies": entries}), samples=samples)
    res = selftrig.Results(raw, selftrig.Scenario.from_toml(base))
    assert res.strategies == ["continuous", "event-triggered", "robust self-triggered"]
    assert res.cases == [{"eta": 2.0}, {"eta": 8.0}]
    assert runs[0].cases == [{}]
    assert "cases=2" in repr(res)
    robust = "robust self-triggered"
    assert runs[0].run(robust, 2) != runs[1].run(robust, 2)
    for c in range(2):
        assert res.run(robust, 2, case=c) == runs[c].run(robust, 2)
        assert res.run(1, 0, case=c) == runs[c].run(1, 0)
        got, want = res.trajectory(robust, 1, case=c), runs[c].trajectory(robust, 1)
        np.testing.assert_array_equal(got.t_k, want.t_k)
        np.testing.assert_array_equal(got.x_k, want.x_k)
    assert res.run(robust, 2) == runs[0].run(robust, 2)
    for bad in (2, -1, True):
        with pytest.raises(IndexError, match="case"):
            res.run(robust, 0, case=bad)
    with pytest.raises(IndexError, match="case"):
        res.trajectory(robust, 0, case=2)


def test_network_packets_pass_through(cli_json):
    """A scenario with `[network]`: the packet counts are in the document (as the command
    line's), in the run dicts and in the frames' last columns."""
    sc = selftrig.Scenario.example("rigid-body-network")
    res = sc.run(threads=2)
    assert res.to_dict() == cli_json("run", "examples/rigid-body-network.toml", "--format", "json", "--quiet")
    robust = res.run("robust self-triggered", 0)
    assert robust["packets_sent"] == robust["updates"]
    assert 0 < robust["packets_lost"] < robust["packets_sent"]
    assert 0 <= robust["max_delay"] <= 2e-4
    pd = pytest.importorskip("pandas")
    runs = res.runs_frame()
    assert list(runs.columns[-4:]) == ["packets_sent", "packets_lost", "packets_stale", "max_delay"]
    assert runs["packets_sent"].sum() == res.summary_frame()["packets_sent"].sum()
    # Without [network], no such column.
    assert "packets_sent" not in selftrig.Scenario.example("rigid-body").run().runs_frame().columns
