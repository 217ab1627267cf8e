"""Shards, their merge and Dask: the results equal one local run of the batch, exactly (the
JSON document and both CSV files as strings), whatever the number of shards."""

import json
import subprocess
import sys

import pytest
from dask.distributed import Client, LocalCluster

import selftrig
import selftrig.distributed

KINDS = "crates/selftrig-cli/tests/golden/kinds.toml"


@pytest.fixture(scope="module")
def client():
    """Two worker processes of one thread each, on the loopback interface."""
    with LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1", dashboard_address=None
    ) as cluster, Client(cluster) as c:
        yield c


@pytest.fixture(scope="module")
def kinds(root):
    """The scenario of every strategy kind (12 strategies from 5 initial conditions: 60 runs,
    of different costs) and its local run."""
    sc = selftrig.Scenario.load(root / KINDS)
    return sc, sc.run(threads=1)


def same(a: selftrig.Results, b: selftrig.Results) -> None:
    assert a.to_json() == b.to_json()
    assert a.summary_csv() == b.summary_csv()
    assert a.runs_csv() == b.runs_csv()


@pytest.mark.parametrize("shards", [1, 3, 7])
def test_dask_equals_local_run(client, kinds, shards):
    sc, local = kinds
    res = selftrig.distributed.run(sc, client, shards=shards)
    same(res, local)
    assert res.scenario is sc
    assert res.strategies == sc.strategies


def test_default_client_and_shards(client, kinds, monkeypatch):
    """Without arguments: the current client, 4 shards per worker thread (2 here), at most
    one per job."""
    sc, local = kinds
    seen = []
    merge = selftrig._selftrig.merge_shards

    def spy(texts, names):
        seen.append(names)
        return merge(texts, names)

    monkeypatch.setattr(selftrig._selftrig, "merge_shards", spy)
    same(selftrig.distributed.run(sc), local)
    assert seen == [[f"shard {i}/8" for i in range(1, 9)]]
    assert selftrig.distributed.default_shards(jobs=60, threads=2) == 8
    assert selftrig.distributed.default_shards(jobs=5, threads=2) == 5
    assert selftrig.distributed.default_shards(jobs=0, threads=0) == 1


def test_progress_bar_over_shards(client, kinds, capsys):
    pytest.importorskip("tqdm")
    sc, local = kinds
    same(selftrig.distributed.run(sc, client, shards=3, progress=True), local)
    err = capsys.readouterr().err
    assert "3/3" in err and "shard" in err


def test_a_path_and_the_rigid_body(client, root):
    """A scenario file's path works as a Scenario; the paper's Table 1 batch, three strategies
    of different costs, equals its local run."""
    path = root / "examples" / "rigid-body.toml"
    res = selftrig.distributed.run(path, client, shards=5)
    same(res, selftrig.Scenario.load(path).run())


def test_invalid_scenario_raises_before_submitting(client, tmp_path, monkeypatch):
    bad = tmp_path / "bad.toml"
    bad.write_text((selftrig.Scenario.example("rigid-body").to_toml()).replace("horizon = 15.0", "horizon = -1.0"))
    submitted = []
    monkeypatch.setattr(client, "submit", lambda *a, **k: submitted.append(a))
    with pytest.raises(selftrig.ScenarioError) as e:
        selftrig.distributed.run(bad, client)
    assert e.value.key == "simulation.horizon" and e.value.file == str(bad)
    assert submitted == []


def test_bad_arguments_raise_before_submitting(client, kinds, monkeypatch):
    sc, _ = kinds
    monkeypatch.setattr(client, "submit", lambda *a, **k: pytest.fail("submitted"))
    for shards in [0, -2, 1.5, True]:
        with pytest.raises(ValueError, match="shards must be a positive integer"):
            selftrig.distributed.run(sc, client, shards=shards)
    with pytest.raises(ValueError, match="1000001 shards, more than the limit of 1000000"):
        selftrig.distributed.run(sc, client, shards=1_000_001)
    with pytest.raises(ValueError, match="threads must be a positive integer"):
        selftrig.distributed.run(sc, client, threads=0)


def test_no_client_is_a_clear_error(root):
    code = (
        "import selftrig, selftrig.distributed\n"
        "try:\n"
        "    selftrig.distributed.run(selftrig.Scenario.example('rigid-body'))\n"
        "except selftrig.SelftrigError as e:\n"
        "    print(e)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert "no Dask client: pass client=..." in out.stdout


def test_worker_error_names_the_shard(client, kinds):
    """A shard that fails on a worker (here: more threads than the limit) arrives as
    SelftrigError naming the shard, with the worker's SelftrigError as its cause."""
    sc, _ = kinds
    with pytest.raises(selftrig.SelftrigError, match=r"shard [12]/2 failed on a Dask worker: SelftrigError: 100000 threads") as e:
        selftrig.distributed.run(sc, client, shards=2, threads=100_000)
    assert type(e.value.__cause__) is selftrig.SelftrigError


def test_worker_scenario_error_keeps_its_attributes():
    """ScenarioError and SelftrigError pickle by their public names (how Dask sends them)."""
    import pickle

    with pytest.raises(selftrig.ScenarioError) as e:
        selftrig.Scenario.from_toml("name = 1", "x.toml")
    back = pickle.loads(pickle.dumps(e.value))
    assert type(back) is selftrig.ScenarioError
    assert (back.file, back.key, back.line, str(back)) == (e.value.file, e.value.key, e.value.line, str(e.value))
    assert selftrig.SelftrigError.__module__ == "selftrig"


# ------------------------------------------------------------------ shards without Dask


def test_shards_merge_in_any_order(kinds):
    sc, local = kinds
    texts = [sc.run_shard(i, 4) for i in range(1, 5)]
    same(selftrig.merge(texts[::-1]), local)
    merged = selftrig.merge(texts)
    assert merged.scenario.to_toml() == sc.to_toml()
    # Each shard's header, then its runs in job order, its range contiguous and the ranges
    # tiling the batch.
    headers = [json.loads(t.splitlines()[0]) for t in texts]
    assert [h["shard"] for h in headers] == [{"index": i, "count": 4} for i in range(1, 5)]
    ranges = [h["range"] for h in headers]
    assert ranges[0][0] == 0 and ranges[-1][1] == sc._info["jobs"] == 12 * 5
    assert all(a[1] == b[0] for a, b in zip(ranges, ranges[1:]))
    for t, (lo, hi) in zip(texts, ranges):
        assert [json.loads(line)["index"] for line in t.splitlines()[1:]] == list(range(lo, hi))


def test_a_shard_equals_the_command_lines(cli, kinds, tmp_path, root):
    """The text of run_shard holds the lines of `selftrig run --shard` (which writes them as
    they finish: the same set), and shards of either merge together."""
    sc, local = kinds
    code, _, err = cli("run", str(root / KINDS), "--shard", "2/3", "--out", str(tmp_path), "--quiet", "--threads", "2")
    assert code == 0, err
    from_cli = (tmp_path / "runs.jsonl").read_text()
    mine = sc.run_shard(2, 3)
    assert sorted(mine.splitlines()) == sorted(from_cli.splitlines())
    same(selftrig.merge([sc.run_shard(1, 3), from_cli, sc.run_shard(3, 3)]), local)


def merge_error(texts, names=None) -> str:
    with pytest.raises(selftrig.SelftrigError) as e:
        selftrig.merge(texts, names)
    return str(e.value)


def test_missing_doubled_foreign_and_broken_shards_are_refused(kinds):
    sc, _ = kinds
    t = [sc.run_shard(i, 3) for i in range(1, 4)]
    assert merge_error([t[0], t[2]]) == "1 of 3 shards missing: 2"
    assert merge_error([t[0], t[1], t[1], t[2]]) == "shard 2/3 is given twice: shard text 2 and shard text 3"
    other = selftrig.Scenario.from_toml(sc.to_toml().replace("horizon = 4.0", "horizon = 3.0"), "other.toml")
    msg = merge_error([t[0], other.run_shard(2, 3), t[2]], ["a.jsonl", "b.jsonl", "c.jsonl"])
    assert msg.startswith("b.jsonl is a shard of another batch than a.jsonl: scenario `golden-kinds`")
    assert merge_error([t[0], sc.run_shard(2, 4), t[2]]) == (
        "shard text 2 is a shard of another batch than shard text 1: cut into 4 shards, not 3"
    )
    cut = "".join(t[1].splitlines(keepends=True)[:-1])
    assert merge_error([t[0], cut, t[2]]).startswith("shard 2/3 in shard text 2 is incomplete: ")
    assert merge_error(["not json\n"]).startswith("shard text 1:1: not the header of a runs.jsonl")
    assert merge_error([]) == "no shard to merge"
    assert merge_error(["\n"]) .startswith("shard text 1 is empty")
    with pytest.raises(selftrig.SelftrigError, match="2 names for 3 shard texts"):
        selftrig.merge(t, ["a", "b"])
    with pytest.raises(TypeError, match="a list of shard texts"):
        selftrig.merge(t[0])


def test_merge_errors_are_the_command_lines(cli, kinds, tmp_path):
    """The same message as `selftrig merge` of the same files (a missing and a doubled
    shard)."""
    sc, _ = kinds
    paths = []
    for i in (1, 2, 2):
        p = tmp_path / f"s{len(paths)}.jsonl"
        p.write_text(sc.run_shard(i, 3))
        paths.append(str(p))
    for given in (paths[:1], paths):
        code, _, err = cli("merge", *given, "--out", str(tmp_path / "out"))
        assert code != 0
        msg = merge_error([open(p).read() for p in given], given)
        assert msg in err, (msg, err)


def test_shard_arguments_are_checked(kinds):
    sc, _ = kinds
    with pytest.raises(selftrig.SelftrigError, match=r"shard 4/3: I must be between 1 and N"):
        sc.run_shard(4, 3)
    limit = selftrig.distributed.MAX_SHARDS
    with pytest.raises(selftrig.SelftrigError, match=f"N between 1 and {limit} "):
        sc.run_shard(1, limit + 1)
    assert json.loads(sc.run_shard(limit, limit).splitlines()[0])["range"] == [60, 60]
    with pytest.raises(selftrig.SelftrigError, match=r"`-1/3` is not a shard"):
        sc.run_shard(-1, 3)
    with pytest.raises(TypeError, match="shard count must be an integer"):
        sc.run_shard(1, 2.0)
    # More shards than jobs: empty shards, still merged into the whole batch.
    texts = [sc.run_shard(i, 70) for i in range(1, 71)]
    assert sum(len(t.splitlines()) == 1 for t in texts) >= 10
    assert sum(len(t.splitlines()) - 1 for t in texts) == 60
    assert selftrig.merge(texts).to_json() == kinds[1].to_json()


def test_more_shards_than_jobs_are_capped_with_a_warning(client, kinds, monkeypatch):
    """shards=10000 on a batch of 60 jobs: 60 shards (one per job) run and merge, with a
    UserWarning naming the cap, not 10000 tasks of which 9940 run nothing."""
    sc, local = kinds
    seen, submitted = [], []
    merge = selftrig._selftrig.merge_shards
    submit = client.submit

    def spy(texts, names):
        seen.append(names)
        return merge(texts, names)

    def counting_submit(*a, **k):
        submitted.append(k.get("key"))
        return submit(*a, **k)

    monkeypatch.setattr(selftrig._selftrig, "merge_shards", spy)
    monkeypatch.setattr(client, "submit", counting_submit)
    with pytest.warns(UserWarning, match=r"shards=10000 is more than the 60 jobs of the batch; capped at 60 shards"):
        res = selftrig.distributed.run(sc, client, shards=10000)
    same(res, local)
    assert seen == [[f"shard {i}/60" for i in range(1, 61)]]
    assert len(submitted) == 60
    # At most one shard per job: no warning.
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        same(selftrig.distributed.run(sc, client, shards=60), local)


def test_import_selftrig_makes_distributed_available_without_dask():
    """`import selftrig` gives `selftrig.distributed` on first use (PEP 562), and imports
    Dask only when a run needs it (a clean interpreter)."""
    code = (
        "import sys, selftrig\n"
        "assert 'selftrig.distributed' not in sys.modules\n"
        "run = selftrig.distributed.run\n"
        "assert callable(run) and run.__module__ == 'selftrig.distributed'\n"
        "assert 'distributed' in dir(selftrig)\n"
        "print(sorted(m for m in sys.modules if m.split('.')[0] in ('dask', 'distributed')))\n"
        "try:\n"
        "    selftrig.no_such_thing\n"
        "except AttributeError as e:\n"
        "    print(e)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    lines = out.stdout.splitlines()
    assert lines[0] == "[]", out.stdout
    assert lines[1] == "module 'selftrig' has no attribute 'no_such_thing'"


TABLE = '{"rule": "", "regions": [{"lower": [-1.0], "upper": [0.0], "tau_lo": 0.1}, {"lower": [0.0], "upper": [1.0], "tau_lo": 0.3}]}'
TABLE_SCENARIO = """name = "table"
[model]
states = ["x"]
inputs = ["u"]
dynamics = ["-x + u"]
[controller]
law = ["-2*x"]
[simulation]
horizon = 2.0
[initial_conditions]
points = [[-0.9], [-0.3], [0.4], [0.8]]
[[strategy]]
name = "table"
kind = "region-table"
table = "tab.json"
fallback = 0.05
[[strategy]]
name = "p"
kind = "periodic"
period = 0.05
"""


def test_a_region_table_file_travels_with_the_shard_tasks(client, tmp_path):
    """The files a scenario reads go with its shard tasks: a worker that cannot see the table
    (here: a task told that the scenario is in another directory) runs its shard from the
    copy the client read, and the shards merge into the local run; over Dask as well."""
    (tmp_path / "tab.json").write_text(TABLE)
    (tmp_path / "s.toml").write_text(TABLE_SCENARIO)
    sc = selftrig.Scenario.load(tmp_path / "s.toml")
    local = sc.run(threads=1)
    files = sc._info["files"]
    assert files == {"tab.json": TABLE}
    elsewhere = str(tmp_path / "nowhere" / "s.toml")
    with pytest.raises(selftrig.ScenarioError, match="tab.json"):
        selftrig.distributed._run_shard(sc.to_toml(), elsewhere, 1, 2, None)
    texts = [selftrig.distributed._run_shard(sc.to_toml(), elsewhere, i, 2, None, files) for i in (1, 2)]
    merged = selftrig.merge(texts)
    same(merged, local)
    # The merged scenario carries the table: it runs again, and in shards, with no file.
    same(merged.scenario.run(threads=1), local)
    same(selftrig.merge([merged.scenario.run_shard(i, 2) for i in (1, 2)]), local)
    same(selftrig.distributed.run(sc, client, shards=2), local)
