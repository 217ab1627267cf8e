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
