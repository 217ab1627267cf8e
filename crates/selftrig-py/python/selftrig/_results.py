"""The results of a batch of runs, as dicts, pandas DataFrames and numpy arrays."""

from __future__ import annotations

import io
import json
from dataclasses import dataclass
from typing import Any, Dict, List, Optional, Protocol, Union

import numpy as np


class ScenarioLike(Protocol):
    """What results read of the scenario that was run (a :class:`selftrig.Scenario`; named
    here by its attributes so that this module does not import the one that imports it)."""

    @property
    def name(self) -> str: ...

    @property
    def states(self) -> List[str]: ...

    @property
    def inputs(self) -> List[str]: ...


@dataclass(frozen=True)
class Trajectory:
    """One run's trajectory.

    ``t_k`` (shape ``(K,)``) and ``x_k`` (``(K, n)``) are the sampling instants and the
    sampled states. ``t``, ``x`` (``(N, n)``) and ``u`` (``(N, m)``) are the state and the
    input on the uniform grid of step ``dt`` when ``run(dt=...)`` was asked for (from the
    integrator's dense output), else ``None``.
    """

    t_k: np.ndarray
    x_k: np.ndarray
    t: Optional[np.ndarray] = None
    x: Optional[np.ndarray] = None
    u: Optional[np.ndarray] = None

    @property
    def intervals(self) -> np.ndarray:
        """The inter-sampling times ``t_{k+1} - t_k``."""
        return np.diff(self.t_k)


class Results:
    """What :meth:`Scenario.run` returns: the same numbers as ``selftrig run``."""

    def __init__(self, raw: Dict[str, Any], scenario: ScenarioLike):
        self._raw = raw
        self._doc = json.loads(raw["document"])
        self.scenario = scenario
        """The scenario that was run."""

    def to_dict(self) -> Dict[str, Any]:
        """The document of ``selftrig run --format json``, as Python data."""
        return json.loads(self._raw["document"])

    def to_json(self) -> str:
        """The document of ``selftrig run --format json``, as JSON text."""
        return self._raw["document"]

    @property
    def strategies(self) -> List[str]:
        """Strategy names, in order (each once, also with a ``[sweep]``)."""
        names: List[str] = []
        for s in self._doc["strategies"]:
            if s["name"] not in names:
                names.append(s["name"])
        return names

    @property
    def cases(self) -> List[Dict[str, float]]:
        """The parameter cases of a ``[sweep]``, in order: the swept parameters' values of each
        (``[{}]``, one case with nothing swept, without a ``[sweep]``). The document then has
        one entry per strategy and case, strategy by strategy; ``case=`` of :meth:`run` and
        :meth:`trajectory` is an index into this list."""
        first = self._doc["strategies"][0]["name"] if self._doc["strategies"] else None
        return [dict(s.get("parameters", {})) for s in self._doc["strategies"] if s["name"] == first] or [{}]

    def summary_csv(self) -> str:
        """The text of ``summary.csv`` (``selftrig run --out DIR``)."""
        return self._raw["summary_csv"]

    def runs_csv(self) -> str:
        """The text of ``runs.csv``."""
        return self._raw["runs_csv"]

    def summary_frame(self):
        """``summary.csv`` as a pandas DataFrame: one row per strategy (per strategy and
        parameter case with a ``[sweep]``, the swept parameters' values in columns after
        ``kind``). The means
        (``cost_mean``, ``updates_mean``, ``mean_interval``) are over the runs that ended
        ``ok``, whose number is the ``ok`` column (of ``runs``); NaN when none did."""
        import pandas as pd

        return pd.read_csv(io.StringIO(self._raw["summary_csv"]), keep_default_na=False, na_values=[""])

    def runs_frame(self):
        """``runs.csv`` as a pandas DataFrame: one row per run."""
        import pandas as pd

        return pd.read_csv(io.StringIO(self._raw["runs_csv"]), keep_default_na=False, na_values=[""])

    def _strategy_index(self, strategy: Union[str, int]) -> int:
        names = self.strategies
        if isinstance(strategy, int) and not isinstance(strategy, bool):
            if not 0 <= strategy < len(names):
                raise IndexError(f"strategy index {strategy} out of range (there are {len(names)})")
            return strategy
        if strategy not in names:
            raise KeyError(f"no strategy named {strategy!r}; there are: {', '.join(names)}")
        return names.index(strategy)

    def _entry_index(self, strategy: Union[str, int], case: int) -> int:
        """The index of the document's entry (and of the recorded runs) of ``strategy`` in
        parameter case ``case``."""
        name = self.strategies[self._strategy_index(strategy)]
        entries = [i for i, s in enumerate(self._doc["strategies"]) if s["name"] == name]
        if isinstance(case, bool) or not isinstance(case, int) or not 0 <= case < len(entries):
            raise IndexError(f"case {case!r} out of range (there are {len(entries)})")
        return entries[case]

    def run(self, strategy: Union[str, int], run: int, case: int = 0) -> Dict[str, Any]:
        """One run's entry of :meth:`to_dict` (cost, updates, intervals, status, ...); ``case``:
        the parameter case of a ``[sweep]`` (:attr:`cases`)."""
        s = self._doc["strategies"][self._entry_index(strategy, case)]
        runs = s["runs"]
        if not 0 <= run < len(runs):
            raise IndexError(f"run {run} out of range (there are {len(runs)})")
        return runs[run]

    def trajectory(self, strategy: Union[str, int], run: int, case: int = 0) -> Trajectory:
        """The sampling instants and sampled states of one run (and the dense grid when
        ``run(dt=...)`` was given); ``case`` as in :meth:`run`. Needs
        ``Scenario.run(trajectories=True)`` (results of shards, merged or from Dask, have
        none)."""
        if "samples" not in self._raw:
            raise ValueError(
                "no trajectories were kept: run with trajectories=True (or dt=...); "
                "results merged from shards (selftrig.merge, selftrig.distributed.run) have none"
            )
        si = self._entry_index(strategy, case)
        runs = self._raw["samples"][si]
        if not 0 <= run < len(runs):
            raise IndexError(f"run {run} out of range (there are {len(runs)})")
        t, x = runs[run]
        n, m = len(self._raw["states"]), len(self._raw["inputs"])
        t_k = np.frombuffer(t, dtype=np.float64).copy()
        x_k = np.frombuffer(x, dtype=np.float64).reshape(-1, n).copy()
        if "grids" not in self._raw:
            return Trajectory(t_k, x_k)
        tg, xg, ug = self._raw["grids"][si][run]
        grid_t = np.frombuffer(tg, dtype=np.float64).copy()
        grid_x = np.frombuffer(xg, dtype=np.float64).reshape(-1, n).copy()
        grid_u = np.frombuffer(ug, dtype=np.float64).reshape(-1, m).copy()
        return Trajectory(t_k, x_k, grid_t, grid_x, grid_u)

    def to_control(self, strategy: Union[str, int], run: int, case: int = 0):
        """One run as a ``control.TimeResponseData`` (python-control): the state on the dense
        grid when ``dt`` was given, else the sampled states (``case`` as in :meth:`run`);
        states labelled with the scenario's names; ``success`` false, with the status in
        ``message``, for a run that did not end ``ok``."""
        import control

        tr = self.trajectory(strategy, run, case)
        entry = self.run(strategy, run, case)
        ok = entry["status"] == "ok"
        if tr.t is not None:
            t, x, u, labels = tr.t, tr.x, tr.u.T, {"input_labels": self.scenario.inputs}
        else:
            t, x, u, labels = tr.t_k, tr.x_k, None, {}
        data = control.TimeResponseData(
            t,
            x.T,
            x.T,
            u,
            output_labels=self.scenario.states,
            state_labels=self.scenario.states,
            **labels,
            issiso=False,
            title=f"{self.scenario.name}: {self.strategies[self._strategy_index(strategy)]}{_case_text(self.cases, case)}, run {run}",
        )
        data.success = ok
        data.message = "ok" if ok else f"{entry['status']}: {entry.get('status_detail') or ''}".strip()
        return data

    def __repr__(self) -> str:
        cases = len(self.cases)
        more = f", cases={cases}" if cases > 1 else ""
        return f"Results({self.scenario.name!r}, strategies={self.strategies}{more})"


def _case_text(cases: List[Dict[str, float]], case: int) -> str:
    """`` (eta = 1.5)`` for a case of a ``[sweep]``, empty without one."""
    values = cases[case] if 0 <= case < len(cases) else {}
    return f" ({', '.join(f'{k} = {v!r}' for k, v in values.items())})" if values else ""
