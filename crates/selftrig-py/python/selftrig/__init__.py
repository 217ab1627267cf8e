"""selftrig: robust self-triggered sampling of uncertain nonlinear control systems.

The Rust engine of the ``selftrig`` command line, from Python::

    import selftrig
    sc = selftrig.Scenario.example("rigid-body")       # the paper's Table 1 setting
    res = sc.run(trajectories=True)
    res.summary_frame()                                 # pandas: one row per strategy
    tr = res.trajectory("robust self-triggered", 0)     # numpy: t_k, x_k
    selftrig.sampler.robust_interval([0.1, 1.0], nu=[0.42, 61.1945, 10.0, 1e-6])

On a Dask cluster: ``selftrig.distributed.run(sc, client)`` (the same results, from shards
run on the workers); for other schedulers, ``sc.run_shard(i, n)`` on each worker and
``selftrig.merge(texts)`` of what they return.

Errors: :class:`ScenarioError` (a ``ValueError``) names the file, key, line and column of a
bad scenario; :class:`SelftrigError` is every other failure. A Rust panic never reaches
Python: it becomes a ``SelftrigError``.
"""

from . import sampler
from ._results import Results, Trajectory
from ._scenario import Scenario, expression, linear, merge, reproduce
from ._selftrig import ScenarioError, SelftrigError, __version__

__all__ = [
    "Scenario",
    "Results",
    "Trajectory",
    "linear",
    "reproduce",
    "merge",
    "expression",
    "sampler",
    "ScenarioError",
    "SelftrigError",
    "__version__",
]
