"""The results of a batch of runs, as dicts, pandas DataFrames and numpy arrays."""

from __future__ import annotations

import io
import json
import math
from dataclasses import dataclass
from typing import Any, Dict, List, Optional, Protocol, Union

import numpy as np

from . import _selftrig

#: The most initial conditions :meth:`Results.plot` draws (as ``--figure-runs``).
MAX_FIGURE_RUNS = 100


class ScenarioLike(Protocol):
    """What results read of the scenario that was run (a :class:`selftrig.Scenario`; named here
    by its attributes so that this module does not import the one that imports it).
    """

    @property
    def name(self) -> str: ...

    @property
    def states(self) -> List[str]: ...

    @property
    def inputs(self) -> List[str]: ...

    @property
    def file(self) -> str: ...

    @property
    def files(self) -> Optional[Dict[str, str]]: ...

    def to_toml(self) -> str: ...


@dataclass(frozen=True)
class Trajectory:
    """One run's trajectory.

    Parameters
    ----------
    t_k : numpy.ndarray
        The sampling instants, shape ``(K,)``.
    x_k : numpy.ndarray
        The sampled states, shape ``(K, n)``.
    t : numpy.ndarray, optional
        The uniform grid of step ``dt`` when ``run(dt=...)`` was asked for, shape ``(N,)``.
    x : numpy.ndarray, optional
        The state on that grid (from the integrator's dense output), shape ``(N, n)``.
    u : numpy.ndarray, optional
        The input on that grid, shape ``(N, m)``.

    Examples
    --------
    >>> import selftrig
    >>> res = selftrig.linear([[0.0]], [[1.0]], [[2.0]]).run(trajectories=True)
    >>> tr = res.trajectory("periodic 10 ms", 0)
    >>> tr.x_k.shape[1], tr.t is None
    (1, True)
    """

    t_k: np.ndarray
    x_k: np.ndarray
    t: Optional[np.ndarray] = None
    x: Optional[np.ndarray] = None
    u: Optional[np.ndarray] = None

    @property
    def intervals(self) -> np.ndarray:
        """The inter-sampling times ``t_{k+1} - t_k``.

        Examples
        --------
        >>> import selftrig
        >>> res = selftrig.linear([[0.0]], [[1.0]], [[2.0]]).run(trajectories=True)
        >>> float(res.trajectory("periodic 10 ms", 0).intervals[0])
        0.01
        """
        return np.diff(self.t_k)


class Results:
    """What :meth:`Scenario.run` returns: the same numbers as ``selftrig run``.

    Parameters
    ----------
    raw : dict
        The native module's results.
    scenario : Scenario
        The scenario that was run.

    Examples
    --------
    >>> import selftrig
    >>> res = selftrig.linear([[0.0]], [[1.0]], [[2.0]]).run(trajectories=True)
    >>> res
    Results('linear', strategies=['continuous', 'periodic 10 ms'])
    """

    def __init__(self, raw: Dict[str, Any], scenario: ScenarioLike):
        self._raw = raw
        self._doc = json.loads(raw["document"])
        self.scenario = scenario
        """The scenario that was run."""

    def to_dict(self) -> Dict[str, Any]:
        """The document of ``selftrig run --format json``, as Python data.

        Returns
        -------
        dict
            A fresh copy of the document.

        Examples
        --------
        >>> import selftrig
        >>> res = selftrig.linear([[0.0]], [[1.0]], [[2.0]]).run(trajectories=True)
        >>> res.to_dict()["scenario"]
        'linear'
        """
        doc: Dict[str, Any] = json.loads(self._raw["document"])
        return doc

    def to_json(self) -> str:
        """The document of ``selftrig run --format json``, as JSON text.

        Returns
        -------
        str
            The text.

        Examples
        --------
        >>> import selftrig
        >>> res = selftrig.linear([[0.0]], [[1.0]], [[2.0]]).run(trajectories=True)
        >>> res.to_json().startswith("{")
        True
        """
        return str(self._raw["document"])

    @property
    def strategies(self) -> List[str]:
        """Strategy names, in order (each once, also with a ``[sweep]``).

        Examples
        --------
        >>> import selftrig
        >>> res = selftrig.linear([[0.0]], [[1.0]], [[2.0]]).run(trajectories=True)
        >>> res.strategies
        ['continuous', 'periodic 10 ms']
        """
        names: List[str] = []
        for s in self._doc["strategies"]:
            if s["name"] not in names:
                names.append(s["name"])
        return names

    @property
    def cases(self) -> List[Dict[str, float]]:
        """The parameter cases of a ``[sweep]``, in order: the swept parameters' values of each
        (``[{}]``, one case with nothing swept, without a ``[sweep]``).

        The document then has one entry per strategy and case, strategy by strategy; ``case=`` of
        :meth:`run` and :meth:`trajectory` is an index into this list.

        Examples
        --------
        >>> import selftrig
        >>> res = selftrig.linear([[0.0]], [[1.0]], [[2.0]]).run(trajectories=True)
        >>> res.cases
        [{}]
        """
        first = self._doc["strategies"][0]["name"] if self._doc["strategies"] else None
        return [dict(s.get("parameters", {})) for s in self._doc["strategies"] if s["name"] == first] or [{}]

    def summary_csv(self) -> str:
        """The text of ``summary.csv`` (``selftrig run --out DIR``).

        Returns
        -------
        str
            The CSV text.

        Examples
        --------
        >>> import selftrig
        >>> res = selftrig.linear([[0.0]], [[1.0]], [[2.0]]).run(trajectories=True)
        >>> res.summary_csv().splitlines()[0].split(",")[:3]
        ['strategy', 'kind', 'cost_mean']
        """
        return str(self._raw["summary_csv"])

    def runs_csv(self) -> str:
        """The text of ``runs.csv``.

        Returns
        -------
        str
            The CSV text, one row per run.

        Examples
        --------
        >>> import selftrig
        >>> res = selftrig.linear([[0.0]], [[1.0]], [[2.0]]).run(trajectories=True)
        >>> len(res.runs_csv().splitlines()) == 1 + 2 * 10
        True
        """
        return str(self._raw["runs_csv"])

    def summary_frame(self) -> Any:
        """``summary.csv`` as a pandas DataFrame.

        One row per strategy (per strategy and parameter case with a ``[sweep]``, the swept
        parameters' values in columns after ``kind``). The means (``cost_mean``,
        ``updates_mean``, ``mean_interval``) are over the runs that ended ``ok``, whose number is
        the ``ok`` column (of ``runs``); NaN when none did.

        Returns
        -------
        pandas.DataFrame
            The summary.

        Raises
        ------
        ImportError
            When pandas is not installed.

        Examples
        --------
        >>> import selftrig
        >>> res = selftrig.linear([[0.0]], [[1.0]], [[2.0]]).run(trajectories=True)
        >>> list(res.summary_frame()["strategy"])
        ['continuous', 'periodic 10 ms']
        """
        import pandas as pd

        return pd.read_csv(io.StringIO(self._raw["summary_csv"]), keep_default_na=False, na_values=[""])

    def runs_frame(self) -> Any:
        """``runs.csv`` as a pandas DataFrame: one row per run.

        Returns
        -------
        pandas.DataFrame
            The runs.

        Raises
        ------
        ImportError
            When pandas is not installed.

        Examples
        --------
        >>> import selftrig
        >>> res = selftrig.linear([[0.0]], [[1.0]], [[2.0]]).run(trajectories=True)
        >>> len(res.runs_frame())
        20
        """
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
        """One run's entry of :meth:`to_dict` (cost, updates, intervals, status, ...).

        Parameters
        ----------
        strategy : str or int
            The strategy, by name or index.
        run : int
            The run (the index of its initial condition).
        case : int, default 0
            The parameter case of a ``[sweep]`` (:attr:`cases`).

        Returns
        -------
        dict
            The run's entry.

        Raises
        ------
        KeyError
            For an unknown strategy name.
        IndexError
            For an index out of range.

        Examples
        --------
        >>> import selftrig
        >>> res = selftrig.linear([[0.0]], [[1.0]], [[2.0]]).run(trajectories=True)
        >>> res.run("continuous", 0)["status"]
        'ok'
        """
        s = self._doc["strategies"][self._entry_index(strategy, case)]
        runs = s["runs"]
        if not 0 <= run < len(runs):
            raise IndexError(f"run {run} out of range (there are {len(runs)})")
        entry: Dict[str, Any] = runs[run]
        return entry

    def trajectory(self, strategy: Union[str, int], run: int, case: int = 0) -> Trajectory:
        """The sampling instants and sampled states of one run (and the dense grid when
        ``run(dt=...)`` was given).

        Parameters
        ----------
        strategy : str or int
            The strategy, by name or index.
        run : int
            The run.
        case : int, default 0
            As in :meth:`run`.

        Returns
        -------
        Trajectory
            The run's trajectory.

        Raises
        ------
        ValueError
            When no trajectories were kept (``Scenario.run(trajectories=True)``; results of
            shards, merged or from Dask, have none).
        KeyError, IndexError
            As for :meth:`run`.

        Examples
        --------
        >>> import selftrig
        >>> res = selftrig.linear([[0.0]], [[1.0]], [[2.0]]).run(trajectories=True)
        >>> float(res.trajectory("periodic 10 ms", 0).t_k[0])
        0.0
        """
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

    def to_control(self, strategy: Union[str, int], run: int, case: int = 0) -> Any:
        """One run as a ``control.TimeResponseData`` (python-control).

        The state on the dense grid when ``dt`` was given, else the sampled states; states
        labelled with the scenario's names; ``success`` false, with the status in ``message``,
        for a run that did not end ``ok``.

        Parameters
        ----------
        strategy : str or int
            The strategy.
        run : int
            The run.
        case : int, default 0
            As in :meth:`run`.

        Returns
        -------
        control.TimeResponseData
            The response.

        Raises
        ------
        ImportError
            When python-control is not installed.
        ValueError, KeyError, IndexError
            As for :meth:`trajectory`.

        Examples
        --------
        >>> import selftrig
        >>> res = selftrig.linear([[0.0]], [[1.0]], [[2.0]]).run(trajectories=True)
        >>> res.to_control("periodic 10 ms", 0).success
        True
        """
        import control

        tr = self.trajectory(strategy, run, case)
        entry = self.run(strategy, run, case)
        ok = entry["status"] == "ok"
        if tr.t is not None and tr.x is not None and tr.u is not None:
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

    def plot(self, runs: int = 3, dt: Optional[float] = None, threads: Optional[int] = None) -> Dict[str, Any]:
        """The figures of ``selftrig run --out DIR --figures`` as matplotlib figures.

        For each of the first ``runs`` initial conditions, ``figure-response-III`` (every
        strategy's state response on the grid of step ``dt``) and, when a strategy samples,
        ``figure-intervals-III`` (the inter-sampling times, log axis); then ``figure-summary``
        (each strategy's mean cost, relative to continuous control's, against its mean interval).
        The figures' runs are simulated again (deterministic: the same runs, bit for bit); with a
        ``[sweep]``, the figures are those of its first case. The figures are not registered with
        pyplot: a notebook shows one that is a cell's value; ``fig.savefig(...)`` saves it.

        Parameters
        ----------
        runs : int, default 3
            How many initial conditions get figures (1 to 100, as ``--figure-runs``).
        dt : float, optional
            The grid step of the responses [s] (default: the horizon over 2000).
        threads : int, optional
            Worker threads (default: all cores).

        Returns
        -------
        dict of str to matplotlib.figure.Figure
            The figures by the stem of the command line's file names, in its order.

        Raises
        ------
        ImportError
            When matplotlib is not installed (saying how to install it).
        ValueError
            For ``runs`` or ``dt`` out of range, or ``threads`` 0.
        selftrig.SelftrigError
            When the runs cannot be simulated.

        Examples
        --------
        >>> import selftrig
        >>> res = selftrig.linear([[0.0]], [[1.0]], [[2.0]]).run(trajectories=True)
        >>> figs = res.plot(runs=1)
        >>> list(figs)
        ['figure-response-000', 'figure-intervals-000', 'figure-summary']
        >>> figs["figure-response-000"].axes[0].get_title()
        'x1(t)'
        """
        if isinstance(runs, bool) or not isinstance(runs, int) or not 1 <= runs <= MAX_FIGURE_RUNS:
            raise ValueError(f"runs must be an integer from 1 to {MAX_FIGURE_RUNS}, got {runs!r}")
        if dt is not None and not (isinstance(dt, (int, float)) and not isinstance(dt, bool) and math.isfinite(dt) and dt > 0):
            raise ValueError(f"dt must be a positive finite number of seconds or None, got {dt!r}")
        from . import _figures

        _figures._matplotlib_figure()  # a missing matplotlib is said before anything runs
        sc = self.scenario
        text = _selftrig.run_figures(sc.to_toml(), sc.file, self.summary_csv(), runs, None if dt is None else float(dt), threads, sc.files)
        return {d["stem"]: _figures.draw(d) for d in json.loads(text)}

    def __repr__(self) -> str:
        cases = len(self.cases)
        more = f", cases={cases}" if cases > 1 else ""
        return f"Results({self.scenario.name!r}, strategies={self.strategies}{more})"


def _case_text(cases: List[Dict[str, float]], case: int) -> str:
    """`` (eta = 1.5)`` for a case of a ``[sweep]``, empty without one."""
    values = cases[case] if 0 <= case < len(cases) else {}
    return f" ({', '.join(f'{k} = {v!r}' for k, v in values.items())})" if values else ""
