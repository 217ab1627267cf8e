"""Sweeps on a Dask cluster: the batch cut into shards, one task per shard, merged locally.

    from dask.distributed import Client
    import selftrig                            # selftrig.distributed: imported on first use

    client = Client("scheduler:8786")          # or LocalCluster(...), or any running client
    sc = selftrig.Scenario.load("sweep.toml")
    res = selftrig.distributed.run(sc, shards=64, progress=True)
    res.to_json() == sc.run().to_json()        # True: the same numbers, to the last bit

Each task carries only the scenario's text, its file name and the shard's index and count;
the worker runs that shard (:meth:`selftrig.Scenario.run_shard`, the ``selftrig run --shard
I/N`` of the command line) and sends back the text of its ``runs.jsonl`` (a few hundred bytes
a run, exact floats), and the shards are merged here (:func:`selftrig.merge`). The workers
need the same version of ``selftrig`` installed (a shard of another version is refused by
the merge).
"""

from __future__ import annotations

import os
import warnings
from typing import Any, Dict, List, Optional, Union, cast

from . import _selftrig
from ._results import Results
from ._scenario import Scenario, check_threads

__all__ = ["run", "default_shards", "MAX_SHARDS"]

MAX_SHARDS = 1_000_000
"""The most shards a batch may be cut into (``selftrig::batch::shard::MAX_SHARDS``)."""


def _run_shard(text: str, file: str, index: int, count: int, threads: Optional[int], files: Optional[Dict[str, str]] = None) -> str:
    """The task: shard ``index`` of ``count`` of the scenario ``text``, as ``runs.jsonl`` text;
    ``files``, the files the scenario reads (a region table), read on the client, so that a
    worker needs no path to them. Module-level, so that Dask sends it by name and not by
    value."""
    return _selftrig.run_shard(text, file, index, count, threads, files)


def default_shards(jobs: int, threads: int) -> int:
    """The number of shards :func:`run` cuts a batch into.

    4 per worker thread (so that a slow worker or a heavy shard does not leave the others idle
    at the end), at most one per job, at least 1.

    Parameters
    ----------
    jobs : int
        The runs of the batch.
    threads : int
        The worker threads of the cluster, in all.

    Returns
    -------
    int
        The number of shards.

    Examples
    --------
    >>> import selftrig
    >>> selftrig.distributed.default_shards(1000, 8), selftrig.distributed.default_shards(5, 8)
    (32, 5)
    """
    return max(1, min(4 * max(threads, 1), jobs))


def _client(client: Any) -> Any:
    try:
        from distributed import Client
    except ImportError:  # pragma: no cover - the test extra installs it
        raise ImportError("selftrig.distributed needs Dask: pip install dask distributed") from None
    if client is not None:
        return client
    try:
        return cast(Any, Client).current()
    except ValueError:
        raise _selftrig.SelftrigError(
            "selftrig.distributed.run: no Dask client: pass client=..., or make one first "
            "(dask.distributed.Client(address) or Client(LocalCluster(...)))"
        ) from None


def run(
    scenario: "Union[Scenario, os.PathLike[str], str]",
    client: Any = None,
    shards: Optional[int] = None,
    progress: bool = False,
    threads: Optional[int] = 1,
) -> Results:
    """Run the batch of ``scenario`` on a Dask cluster.

    Each task carries the scenario's text and one shard's index and count, its worker runs the
    shard (:meth:`selftrig.Scenario.run_shard`) and sends back its ``runs.jsonl`` text, and the
    shards are merged here (:func:`selftrig.merge`). Tasks are keyed by the scenario's
    fingerprint and the shard, so a repeated call with the same client reuses the shards it
    still holds. Only the results travel back, no trajectories.

    Parameters
    ----------
    scenario : Scenario, str or os.PathLike
        The scenario, or the path of a scenario file.
    client : dask.distributed.Client, optional
        The client (default: the current one).
    shards : int, optional
        How many tasks the batch is cut into (balanced by expected work, contiguous in job
        order; default :func:`default_shards` of the workers' threads; more shards than the
        batch has jobs are capped at its number of jobs, with a ``UserWarning``).
    progress : bool, default False
        A tqdm bar over the shards as they complete.
    threads : int or None, default 1
        Threads each shard uses on its worker (``None``: all of the worker machine's cores).

    Returns
    -------
    Results
        The same results as ``scenario.run()``: ``to_json()``, ``summary_csv()`` and
        ``runs_csv()`` are identical strings.

    Raises
    ------
    ImportError
        When Dask is not installed.
    ValueError
        For ``shards`` or ``threads`` out of range.
    selftrig.SelftrigError
        When there is no client, or a shard fails on a worker (naming the shard; the other
        shards are cancelled, as on ``KeyboardInterrupt``).

    Examples
    --------
    >>> import selftrig
    >>> from distributed import Client
    >>> sc = selftrig.linear([[0.0]], [[1.0]], [[2.0]])
    >>> with Client(processes=False, n_workers=1, threads_per_worker=2, dashboard_address=None) as client:
    ...     res = selftrig.distributed.run(sc, client, shards=3)
    >>> res.to_json() == sc.run().to_json()
    True
    """
    if not isinstance(scenario, Scenario):
        scenario = Scenario.load(scenario)
    client = _client(client)
    jobs = scenario._info["jobs"]
    if shards is None:
        shards = default_shards(jobs, sum(client.nthreads().values()))
    if isinstance(shards, bool) or not isinstance(shards, int) or shards < 1:
        raise ValueError(f"shards must be a positive integer, got {shards!r}")
    if shards > MAX_SHARDS:
        raise ValueError(f"{shards} shards, more than the limit of {MAX_SHARDS} (that of selftrig run --shard)")
    if shards > max(jobs, 1):
        # An empty shard would still cost a task and its pilot runs, for no run.
        capped = max(jobs, 1)
        warnings.warn(
            f"selftrig.distributed.run: shards={shards} is more than the {jobs} jobs of the batch; "
            f"capped at {capped} shards",
            UserWarning,
            stacklevel=2,
        )
        shards = capped
    check_threads(threads)
    texts = _gather(client, scenario, shards, threads, progress)
    names = [f"shard {i}/{shards}" for i in range(1, shards + 1)]
    return Results(_selftrig.merge_shards(texts, names), scenario)


def _gather(client: Any, scenario: Scenario, count: int, threads: Optional[int], progress: bool) -> List[str]:
    """Submits the shards, and their texts in shard order once all have completed."""
    from distributed import as_completed

    text, file, fp = scenario.to_toml(), scenario.file, scenario._info["fingerprint"]
    files = scenario._info["files"]
    futures: Dict[Any, int] = {}
    for i in range(1, count + 1):
        # The same shard of the same scenario gives the same text: a key Dask can reuse (the
        # threads are in it so that a shard that failed for its threads is not reused).
        key = f"selftrig-shard-{fp}-{i}-of-{count}-threads-{threads}"
        futures[client.submit(_run_shard, text, file, i, count, threads, files, key=key)] = i
    bar = _bar(progress, count)
    texts: Dict[int, str] = {}
    try:
        for fut in cast(Any, as_completed)(list(futures)):
            i = futures[fut]
            try:
                texts[i] = fut.result()
            except Exception as e:
                raise _selftrig.SelftrigError(f"shard {i}/{count} failed on a Dask worker: {type(e).__name__}: {e}") from e
            if bar is not None:
                bar.update(1)
    except BaseException:
        client.cancel([f for f in futures if not f.done()])
        raise
    finally:
        if bar is not None:
            bar.close()
    return [texts[i] for i in range(1, count + 1)]


def _bar(enabled: bool, total: int) -> Any:
    if not enabled:
        return None
    try:
        from tqdm.auto import tqdm
    except ImportError:
        return None
    return tqdm(total=total, unit="shard")

