"""A Monte Carlo sweep of the rigid body, timed locally and through Dask.

    python crates/selftrig-py/benches/dask_sweep.py                 # 100,000 runs
    python crates/selftrig-py/benches/dask_sweep.py --runs 20000    # about a minute on 2 cores
    python crates/selftrig-py/benches/dask_sweep.py --sweep         # over eta too ([sweep])

The batch: the paper's rigid body (Table 1 setting), the robust self-triggered sampler only,
from a seeded ball of initial conditions (radius 1). With ``--sweep``, the plant's ``eta``
takes ``--cases`` values from 1 to 8.2 (a ``[sweep]``; the initial conditions are then
``runs / cases``), where the scenario format has ``[sweep]``.

It times ``Scenario.run(threads=1)``, ``Scenario.run(threads=2)`` and
``selftrig.distributed.run`` on ``LocalCluster(n_workers=2, threads_per_worker=1)`` (the
cluster started, and ``selftrig`` imported on its workers, before the clock starts: a long
sweep pays that once), checks that the three give the same results, and prints runs per
second per core for each and the overhead of Dask against the local run on as many cores.
"""

from __future__ import annotations

import argparse
import sys
import time

import selftrig
import selftrig.distributed


def scenario_text(runs: int, sweep: bool, cases: int) -> str:
    """The TOML text of the sweep."""
    base = selftrig.Scenario.example("rigid-body").to_toml()
    head, _, _ = base.partition("[initial_conditions]")
    count = runs // cases if sweep else runs
    text = head + f"[initial_conditions]\nball = {{ radius = 1.0, count = {count}, seed = 7 }}\n"
    if count > 1_000_000:
        text += f"max_count = {count}\n"
    text += "\n"
    text += '[[strategy]]\nname = "robust self-triggered"\nkind = "robust"\nnu = [0.42, 61.1945, 10.0, 1e-6]\n'
    if sweep:
        text += f"\n[sweep]\neta = {{ from = 1.0, to = 8.2, count = {cases} }}\n"
    return text


def scenario(runs: int, sweep: bool, cases: int) -> selftrig.Scenario:
    text = scenario_text(runs, sweep, cases)
    try:
        return selftrig.Scenario.from_toml(text, "dask-sweep.toml")
    except selftrig.ScenarioError as e:
        if sweep and (e.key.startswith("sweep") or "`sweep`" in e.message):
            sys.exit(f"--sweep: this build of selftrig does not read [sweep] yet ({e})")
        raise


def timed(what: str, f):
    t0 = time.perf_counter()
    r = f()
    dt = time.perf_counter() - t0
    print(f"  {what}: {dt:.2f} s", flush=True)
    return r, dt


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=100_000, help="runs of the sweep (default 100,000)")
    ap.add_argument("--sweep", action="store_true", help="sweep eta as well ([sweep])")
    ap.add_argument("--cases", type=int, default=10, help="values of eta with --sweep (default 10)")
    ap.add_argument("--shards", type=int, default=None, help="Dask shards (default: 4 per worker thread)")
    ap.add_argument("--workers", type=int, default=2, help="Dask worker processes of one thread (default 2)")
    a = ap.parse_args()
    sc = scenario(a.runs, a.sweep, a.cases)
    jobs = sc._info["jobs"]
    print(f"{jobs} runs: rigid body, robust self-triggered, ball of initial conditions"
          + (f", {sc._info['cases']} values of eta" if a.sweep else ""), flush=True)

    from dask.distributed import Client, LocalCluster

    one, t1 = timed("local, 1 thread", lambda: sc.run(threads=1))
    two, t2 = timed("local, 2 threads", lambda: sc.run(threads=2))
    with LocalCluster(n_workers=a.workers, threads_per_worker=1, processes=True, host="127.0.0.1", dashboard_address=None) as cluster:
        with Client(cluster) as client:
            client.run(__import__, "selftrig.distributed")
            shards = a.shards or selftrig.distributed.default_shards(jobs, a.workers)
            dask, td = timed(f"Dask, {a.workers} workers x 1 thread, {shards} shards",
                             lambda: selftrig.distributed.run(sc, client, shards=shards))
    same = one.to_json() == two.to_json() == dask.to_json() and one.runs_csv() == dask.runs_csv()
    print(f"results identical: {same}")
    rows = [("local, 1 thread", t1, 1), ("local, 2 threads", t2, 2), (f"Dask, {a.workers} workers", td, a.workers)]
    print(f"{'':24} {'s':>8} {'runs/s':>9} {'runs/s/core':>12}")
    for name, t, cores in rows:
        print(f"{name:24} {t:8.2f} {jobs / t:9.1f} {jobs / t / cores:12.1f}")
    # Time per run per core, Dask against the local run of 2 threads.
    ratio = (td * a.workers) / (t2 * 2)
    print(f"Dask overhead against the local run of 2 threads, per core: {ratio:.3f}x ({(ratio - 1) * 100:+.1f}%)")
    if not same:
        sys.exit("the results differ")


if __name__ == "__main__":
    main()
