"""selftrig: robust self-triggered sampling of uncertain nonlinear control systems.

The Rust engine of the ``selftrig`` command line, from Python::

    import selftrig
    sc = selftrig.Scenario.example("rigid-body")       # the paper's Table 1 setting
    res = sc.run(trajectories=True)
    res.summary_frame()                                 # pandas: one row per strategy
    tr = res.trajectory("robust self-triggered", 0)     # numpy: t_k, x_k
    selftrig.sampler.robust_interval([0.1, 1.0], nu=[0.42, 61.1945, 10.0, 1e-6])

On a Dask cluster: ``selftrig.distributed.run(sc, client)`` (the same results, from shards
run on the workers; ``selftrig.distributed`` is imported when first used, and Dask only when
it runs); for other schedulers, ``sc.run_shard(i, n)`` on each worker and
``selftrig.merge(texts)`` of what they return.

Errors: :class:`ScenarioError` (a ``ValueError``) names the file, key, line and column of a
bad scenario; :class:`SelftrigError` is every other failure. A Rust panic never reaches
Python: it becomes a ``SelftrigError``.
"""

from typing import Any, List

from . import sampler
from ._documents import (
    CertifyReport,
    CheckReport,
    DesignReport,
    Document,
    GeneratedCode,
    GlobalReport,
    LyapunovReport,
    TimingReport,
    TrafficReport,
    TuneGlobalReport,
    TuneReport,
    VerifyReport,
)
from ._results import Results, Trajectory
from ._scenario import Scenario, expression, linear, merge, reproduce
from ._selftrig import ScenarioError, SelftrigError, __version__

__all__ = [
    "Scenario",
    "Results",
    "Trajectory",
    "Document",
    "DesignReport",
    "TuneReport",
    "VerifyReport",
    "CheckReport",
    "CertifyReport",
    "TimingReport",
    "TrafficReport",
    "GlobalReport",
    "TuneGlobalReport",
    "GeneratedCode",
    "LyapunovReport",
    "linear",
    "reproduce",
    "merge",
    "expression",
    "sampler",
    "ScenarioError",
    "SelftrigError",
    "__version__",
]


def __getattr__(name: str) -> Any:
    """``selftrig.distributed``, imported when first used (PEP 562): ``import selftrig`` does
    not import it, nor Dask, which it imports only when it runs."""
    if name == "distributed":
        import importlib

        return importlib.import_module(".distributed", __name__)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__() -> List[str]:
    return sorted(set(globals()) | {"distributed"})
