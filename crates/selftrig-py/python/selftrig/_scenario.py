"""Scenarios: loading, building from Python data (sympy expressions welcome), running."""

from __future__ import annotations

import copy
import json
import math
import numbers
import os
import re
from typing import Any, Dict, List, Optional, Sequence

from . import _selftrig, _toml
from ._results import Results

# sympy's printer names that differ from the scenario syntax.
_RENAMES = [
    (re.compile(r"\bAbs\("), "abs("),
    (re.compile(r"\bMax\("), "max("),
    (re.compile(r"\bMin\("), "min("),
    (re.compile(r"\bE\b"), "exp(1)"),
]


def expression(e: Any) -> str:
    """The scenario-syntax text of an expression: a string as it is; any other object (a
    sympy expression, a number) through ``str()``, with ``**`` read as a power (``^``) and
    sympy's ``Abs``, ``Max``, ``Min``, ``E`` renamed."""
    if isinstance(e, str):
        return e
    if isinstance(e, bool):
        raise TypeError("a boolean is not an expression")
    text = str(e).replace("**", "^")
    for pattern, new in _RENAMES:
        text = pattern.sub(new, text)
    return text


def _error(file: str, key: str, message: str, text: Optional[str] = None) -> "_selftrig.ScenarioError":
    """A :class:`selftrig.ScenarioError` of a Python call or document, with no line or column
    (there is no file the user wrote): ``str()`` is ``text``, by default ``file: `key`:
    message`` as the command line writes an error without a position."""
    if text is None:
        text = f"{file}: `{key}`: {message}" if key else f"{file}: {message}"
    e = _selftrig.ScenarioError(text)
    e.file, e.key, e.line, e.column, e.message = file, key, None, None, message
    return e


def _non_finite(v: Any) -> Optional[str]:
    """``"NaN"``, ``"inf"`` or ``"-inf"`` for a real number that is not finite (a float, a
    numpy scalar, a sympy number), else ``None``."""
    if isinstance(v, (str, bool)) or not isinstance(v, numbers.Number) and not hasattr(v, "__float__"):
        return None
    try:
        f = float(v)
    except (TypeError, ValueError):
        return None
    if math.isnan(f):
        return "NaN"
    if math.isinf(f):
        return "inf" if f > 0 else "-inf"
    return None


def _expression_at(e: Any, file: str, key: str) -> str:
    """:func:`expression` of the value at ``key`` of a document; a number that is not finite
    is refused there, naming the key (its text, ``nan``, is not an expression)."""
    bad = _non_finite(e)
    if bad is not None:
        raise _error(file, key, f"is {bad}: an expression must be finite")
    return expression(e)


def _expressions(d: Dict[str, Any], file: str = "<dict>") -> Dict[str, Any]:
    """A copy of a scenario document with every expression field made a string."""
    d = copy.deepcopy(d)
    model = d.get("model") or {}
    if "dynamics" in model:
        model["dynamics"] = [_expression_at(e, file, f"model.dynamics[{i}]") for i, e in enumerate(model["dynamics"])]
    controller = d.get("controller") or {}
    if "law" in controller:
        controller["law"] = [_expression_at(e, file, f"controller.law[{i}]") for i, e in enumerate(controller["law"])]
    for j, s in enumerate(d.get("strategy") or []):
        if "gamma" in s:
            s["gamma"] = _expression_at(s["gamma"], file, f"strategy[{j}].gamma")
        if "nu" in s and s["nu"] is not None:
            s["nu"] = [
                v if isinstance(v, (int, float)) and not isinstance(v, bool) else _expression_at(v, file, f"strategy[{j}].nu[{i}]")
                for i, v in enumerate(s["nu"])
            ]
    return d


def _from_document(e: "_selftrig.ScenarioError", file: str, paths: List[str]) -> "_selftrig.ScenarioError":
    """The error ``e`` of the TOML text generated from a document, about the document: its
    key (for an error the TOML layer gives without one, the path of what the line of the
    text holds), no line or column of the text the user never saw."""
    key = e.key
    if not key and e.line is not None and 1 <= e.line <= len(paths):
        key = paths[e.line - 1]
        top = ("missing field `model`", "missing field `controller`", "missing field `simulation`", "missing field `initial_conditions`")
        if e.message.startswith(top) and e.line == 1 and e.column == 1:
            key = ""  # a table missing from the top level (reported at its start)
    return _error(file, key, e.message)


def check_threads(threads: Optional[int]) -> Optional[int]:
    """``threads`` as every function of the package takes it: ``None`` (all cores) or a
    positive integer; anything else is a ``ValueError``."""
    if threads is not None and (isinstance(threads, bool) or not isinstance(threads, int) or threads < 1):
        raise ValueError(f"threads must be a positive integer or None, got {threads!r}")
    return threads


class Scenario:
    """A scenario: a plant, its controller and disturbances, simulation settings, initial
    conditions and the sampling strategies to compare (the schema of the TOML files of the
    command line; see the book).

    Build one with :meth:`load`, :meth:`from_toml`, :meth:`example`, :meth:`from_dict` or
    :func:`selftrig.linear`. It is validated when built: a :class:`selftrig.ScenarioError`
    names the file, the key and the line and column of what is wrong.
    """

    def __init__(self, text: str, file: str, files: Optional[Dict[str, str]] = None):
        # ``files``: the files the scenario reads (a region table), by the name it gives
        # them, when they are not to be read from disk (a scenario merged from shards).
        self._text = text
        self._file = file
        self._info = _selftrig.describe(text, file, files)
        self._files = files

    # ---------------------------------------------------------------- construction
    @classmethod
    def load(cls, path: "os.PathLike[str] | str") -> "Scenario":
        """Read a scenario file (TOML). A missing file raises ``FileNotFoundError``, another
        that cannot be read ``SelftrigError``, an invalid one ``ScenarioError``."""
        path = os.fspath(path)
        try:
            with open(path, encoding="utf-8") as f:
                text = f.read()
        except FileNotFoundError as e:
            raise FileNotFoundError(e.errno, f"cannot read {path}: {e.strerror or e}", path) from None
        except OSError as e:
            raise _selftrig.SelftrigError(f"cannot read {path}: {e.strerror or e}") from None
        return cls(text, path)

    @classmethod
    def from_toml(cls, text: str, name: str = "<string>") -> "Scenario":
        """A scenario from TOML text; ``name`` is the file name used in error messages."""
        return cls(text, name)

    @classmethod
    def example(cls, name: str = "rigid-body") -> "Scenario":
        """A built-in scenario: ``rigid-body`` (the paper's Table 1), ``rigid-body-disturbed``
        (Table 2) or ``rigid-body-robustness`` (for :meth:`verify`)."""
        text = _selftrig.example(name)
        if text is None:
            names = ", ".join(n for n, _ in _selftrig.examples())
            raise ValueError(f"no built-in scenario `{name}`; there are: {names}")
        return cls(text, f"{name}.toml")

    @classmethod
    def from_dict(cls, d: Dict[str, Any], name: str = "<dict>") -> "Scenario":
        """A scenario from a dict that mirrors the TOML schema key for key. Expressions
        (``model.dynamics``, ``controller.law``, ``strategy[i].gamma``, ``strategy[i].nu``
        entries) may be strings or any object whose ``str()`` is an expression once ``**`` is
        read as a power: sympy expressions work as they are. A :class:`selftrig.ScenarioError`
        names the key in ``d`` (``simulation.horizon``, ``strategy[1].nu[0]``), with no line
        or column (``line`` and ``column`` are ``None``)."""
        text, paths = _toml.dumps_with_paths(_expressions(d, name))
        try:
            return cls(text, name)
        except _selftrig.ScenarioError as e:
            # The TOML text is generated: an error names the key of the dict, not a line.
            raise _from_document(e, name, paths) from None

    # ---------------------------------------------------------------- views
    def to_toml(self) -> str:
        """The scenario's TOML text (exactly what :meth:`from_toml` reads back)."""
        return self._text

    @property
    def name(self) -> str:
        """The scenario's ``name``."""
        return self._info["name"]

    @property
    def file(self) -> str:
        """The file name used in messages."""
        return self._file

    @property
    def states(self) -> List[str]:
        """State names, in order."""
        return list(self._info["states"])

    @property
    def inputs(self) -> List[str]:
        """Input names, in order."""
        return list(self._info["inputs"])

    @property
    def strategies(self) -> List[str]:
        """Strategy names, in order."""
        return [n for n, _ in self._info["strategies"]]

    @property
    def initial_conditions(self) -> List[List[float]]:
        """The initial conditions, in run order."""
        return [list(x) for x in self._info["initial_conditions"]]

    def check(self) -> Dict[str, Any]:
        """What the scenario holds (it is valid, or it would not have been built): name,
        states, inputs, disturbances, parameters, strategies (name and kind), initial
        conditions and horizon."""
        i = self._info
        return {
            "name": i["name"],
            "states": list(i["states"]),
            "inputs": list(i["inputs"]),
            "disturbances": list(i["disturbances"]),
            "parameters": [
                {"name": n, "nominal": nom, "actual": act, "range": [lo, hi]} for n, nom, act, lo, hi in i["parameters"]
            ],
            "strategies": [{"name": n, "kind": k} for n, k in i["strategies"]],
            "initial_conditions": len(i["initial_conditions"]),
            "horizon": i["horizon"],
            "text": _selftrig.check_text(self._text, self._file),
        }

    # ---------------------------------------------------------------- design tools
    def design(
        self,
        radius: float,
        certificate: "Optional[os.PathLike[str] | str]" = None,
        seed: int = 1,
        d_max: bool = False,
        delay: Optional[float] = None,
        losses: Optional[int] = None,
    ) -> Dict[str, Any]:
        """The document of ``selftrig design --radius R --format json``: ``L`` of Lemma 1
        (sampled lower estimate and rigorous upper bound over ``|x| <= radius``), ``M1`` and
        ``M2`` (simulation estimates, or ``M1`` proven by a Lyapunov ``certificate`` file of
        ``selftrig lyapunov --format json``), ``tau_star`` and each robust strategy's tuning
        rule (8).

        ``d_max=True`` (``--d-max``) adds each robust strategy's ``network``: ``d_max``, the
        largest transmission delay its tuning tolerates on ``|x| <= radius`` by the
        delay-aware rule; ``delay=D`` (``--delay D``, seconds, as in ``tune`` and ``certify``)
        also checks the rule at ``D``; ``losses=M`` (``--losses M``) allows ``M`` consecutive
        lost packets. A scenario with a ``[network]`` gets the report at its bounds without
        asking."""
        cert = os.fspath(certificate) if certificate is not None else None
        if isinstance(delay, bool):
            raise TypeError("delay is a delay bound in seconds; d_max=True asks for the largest tolerated delay")
        at = float(delay) if delay is not None else None
        m = int(losses) if losses is not None else None
        return json.loads(_selftrig.design(self._text, self._file, float(radius), int(seed), cert, bool(d_max), at, m))

    def tune(
        self,
        delta: float,
        h_max: float,
        nu0: Optional[float] = None,
        L: Optional[float] = None,
        M1: Optional[float] = None,
        M2: Optional[float] = None,
        radius: Optional[float] = None,
        strategy: Optional[str] = None,
        certificate: "Optional[os.PathLike[str] | str]" = None,
        delay: Optional[float] = None,
        losses: Optional[int] = None,
    ) -> Dict[str, Any]:
        """The document of ``selftrig tune --format json``: ``nu`` for Theorem 1 with
        ``nu1 = L``, ``nu3`` from ``h_max`` and the smallest ``nu2`` the tuning rule (8)
        allows for ``delta``; constants not given are read from the robust ``strategy`` (the
        first by default), a ``certificate``, or computed over ``|x| <= radius``, each with
        its source in the document. ``delay=D`` and ``losses=M`` (``--delay``, ``--losses``,
        with ``radius``): ``nu`` for the delay-aware rule; a scenario with a ``[network]`` is
        tuned for its bounds unless these are given."""
        cert = os.fspath(certificate) if certificate is not None else None
        d = float(delay) if delay is not None else None
        m = int(losses) if losses is not None else None
        return json.loads(
            _selftrig.tune(self._text, self._file, float(delta), float(h_max), nu0, L, M1, M2, radius, strategy, cert, d, m)
        )

    def verify(self, samples: int = 8, paths: int = 4, seed: int = 1, threads: Optional[int] = None) -> Dict[str, Any]:
        """The document of ``selftrig verify --format json``: each strategy's claim checked at
        every instant of the dense output, over the corners of the parameter range, ``samples``
        seeded interior points and ``paths`` seeded time-varying paths; ``ok``: every check
        held (the command line then exits 0)."""
        doc, _ = _selftrig.verify_doc(self._text, self._file, int(samples), int(paths), int(seed), check_threads(threads))
        return json.loads(doc)

    def certify(
        self,
        radius: float,
        strategy: Optional[str] = None,
        max_boxes: int = 200_000,
        seed: int = 1,
        order: int = 4,
        threads: Optional[int] = None,
        delay: Optional[float] = None,
        losses: Optional[int] = None,
    ) -> Dict[str, Any]:
        """The document of ``selftrig certify --radius R --format json``: each strategy's claim
        proved by validated integration for every ``x_k`` with ``|x_k| <= radius``, every
        parameter in its range and every disturbance in its bounds (``verdict``: ``proved``,
        ``refuted`` with a simulated ``witness``, or ``undecided`` with the proved fraction).
        ``delay`` (seconds) and ``losses`` prove it over that network (default: the scenario's
        ``[network]``). The command line's text report is under the key ``"text"``, and
        ``"all_proved"`` says whether it would exit 0."""
        if isinstance(delay, bool):
            raise TypeError("delay is a delay bound in seconds")
        doc, text, proved = _selftrig.certify(
            self._text, self._file, float(radius), strategy, int(max_boxes), int(seed), int(order), check_threads(threads),
            None if delay is None else float(delay), None if losses is None else int(losses), self._files,
        )
        out = json.loads(doc)
        out["text"], out["all_proved"] = text, proved
        return out

    def certify_timing(
        self,
        radius: float,
        rule: Optional[str] = None,
        strategy: Optional[str] = None,
        bisections: int = 9,
        cap: float = 1.0,
        order: int = 4,
        threads: Optional[int] = None,
    ) -> Dict[str, Any]:
        """The document of ``selftrig certify --timing --radius R --format json``: the certified
        timing table of an event rule (``rule``: ``"lebesgue:D"`` or ``"relative:C"``; default:
        the claim of ``strategy``, or of the only strategy with one) over the partition of
        ``|x_k| <= radius`` (``bisections`` of each orthant): each box's ``tau_lo`` and
        ``tau_hi``, the boxes ``left_out`` with why. The text report is under ``"text"``."""
        doc, text = _selftrig.certify_timing(
            self._text, self._file, float(radius), rule, strategy, int(bisections), float(cap), int(order), check_threads(threads), self._files,
        )
        out = json.loads(doc)
        out["text"] = text
        return out

    def traffic(
        self,
        strategy: str,
        depth: int = 1,
        kind: Optional[str] = None,
        radius: Optional[float] = None,
        bisections: int = 4,
        cap: float = 1.0,
    ) -> Dict[str, Any]:
        """The document of ``selftrig traffic --strategy NAME --format json``.

        ``kind="petc"`` (the default for a ``petc`` strategy): the regions of a ``petc``
        strategy on a linear loop by their next ``depth`` inter-sample times, in periods.
        ``regions`` (each ``k`` and ``status``: ``reachable`` with a simulated ``witness``,
        ``unreachable`` with its S-procedure ``certificate``, or ``undecided``),
        ``transitions`` (``early``: the check at which a scheduler forces an update, or
        ``None``), ``undecided``, ``average`` (the least and largest long-run average
        interval over every edge not proved unreachable, with their cycles) and ``model``.

        ``kind="timing"`` (the default for an ``event`` strategy): the cells of
        ``|x_k| <= radius`` (``bisections`` of each orthant), each with its certified
        ``tau_lo``, ``tau_hi``, ``window`` (when the next sample can be) and simulated
        ``witness``; ``transitions`` to the cells the next sample can fall in (a validated
        enclosure); ``cap`` is the longest time an ``event`` rule's timing is searched for.

        A strategy the abstraction does not cover, a loop that is not linear (``petc``), a
        missing ``radius`` (``timing``) raise ``SelftrigError`` naming it."""
        if isinstance(depth, bool) or not isinstance(depth, int):
            raise TypeError(f"depth must be an integer, got {depth!r}")
        if depth < 1:
            raise ValueError(f"depth must be at least 1, got {depth}")
        if isinstance(bisections, bool) or not isinstance(bisections, int) or bisections < 0:
            raise ValueError(f"bisections must be a non-negative integer, got {bisections!r}")
        doc = _selftrig.traffic(
            self._text, self._file, str(strategy), depth, kind,
            None if radius is None else float(radius), bisections, float(cap), self._files,
        )
        return json.loads(doc)

    def traffic_export(
        self,
        strategy: str,
        format: str = "uppaal",
        depth: int = 1,
        kind: Optional[str] = None,
        radius: Optional[float] = None,
        bisections: int = 4,
        cap: float = 1.0,
    ) -> str:
        """The traffic model of :meth:`traffic` as ``selftrig traffic --format F`` writes it:
        ``format="uppaal"`` (UPPAAL's XML, one timed automaton), ``"dot"`` (a Graphviz digraph)
        or ``"text"`` (the report)."""
        if format not in ("uppaal", "dot", "text"):
            raise ValueError(f'format must be "uppaal", "dot" or "text", got {format!r}')
        if isinstance(depth, bool) or not isinstance(depth, int) or depth < 1:
            raise ValueError(f"depth must be an integer of at least 1, got {depth!r}")
        return _selftrig.traffic(
            self._text, self._file, str(strategy), depth, kind,
            None if radius is None else float(radius), int(bisections), float(cap), self._files, format,
        )

    def __repr__(self) -> str:
        return f"Scenario({self.name!r}, {len(self.strategies)} strategies, {len(self.initial_conditions)} initial conditions)"

    # ---------------------------------------------------------------- running
    def run(
        self,
        threads: Optional[int] = None,
        trajectories: bool = False,
        dt: Optional[float] = None,
        progress: bool = False,
    ) -> Results:
        """Simulate every strategy from every initial condition, as ``selftrig run`` does.

        The GIL is released while the Rust engine runs; Ctrl-C stops it between runs and
        raises ``KeyboardInterrupt``. ``threads``: worker threads (default: all cores);
        ``trajectories``: keep the sampling instants and sampled states of every run;
        ``dt``: also keep ``x(t)`` and ``u(t)`` on a grid of step ``dt`` from the
        integrator's dense output (implies ``trajectories``); ``progress``: a tqdm bar
        when tqdm is installed.
        """
        total = len(self.strategies) * len(self.initial_conditions)
        bar, callback = _progress(progress, total)
        try:
            raw = _selftrig.run(
                self._text, self._file, check_threads(threads), bool(trajectories), None if dt is None else float(dt), callback, self._files
            )
        finally:
            if bar is not None:
                bar.close()
        return Results(raw, self)

    def run_shard(self, index: int, count: int, threads: Optional[int] = None) -> str:
        """Run shard ``index`` of ``count`` (1-based) of the batch, as ``selftrig run --shard
        I/N`` does: the jobs (strategy x parameter case x initial condition, in the order of
        a full run) cut into ``count`` contiguous slices balanced by expected work. Returns
        the text of the shard's ``runs.jsonl`` (a header with the scenario, then one line per
        run in job order, exact floats), for :func:`selftrig.merge`: what a Dask or Ray task
        returns. The GIL is released and Ctrl-C honoured as in :meth:`run`; ``threads`` as
        there."""
        for what, v in (("index", index), ("count", count)):
            if isinstance(v, bool) or not isinstance(v, int):
                raise TypeError(f"shard {what} must be an integer, got {v!r}")
        return _selftrig.run_shard(self._text, self._file, index, count, check_threads(threads), self._files)

def merge(texts: Sequence[str], names: Optional[Sequence[str]] = None) -> Results:
    """The results of a full batch from the ``runs.jsonl`` texts of all its shards, in any
    order (:meth:`Scenario.run_shard`, or the files of ``selftrig run --shard I/N --out
    DIR``): equal to ``Scenario.run()`` of the scenario the shards carry, to the last bit
    (no trajectories). ``names`` name the texts in errors. A missing, doubled or incomplete
    shard, or one of another scenario or program version, raises ``SelftrigError`` with the
    message of ``selftrig merge``."""
    if isinstance(texts, str):
        raise TypeError("merge takes a list of shard texts, not one string")
    raw = _selftrig.merge_shards(list(texts), None if names is None else [str(n) for n in names])
    return Results(raw, _merged_scenario(raw))


def _merged_scenario(raw: Dict[str, Any]) -> Scenario:
    """The scenario that merged shards carry, with the files they carry."""
    return Scenario(raw["source"], f"{json.loads(raw['document'])['scenario']}.toml", raw["files"] or None)


def reproduce(out: "Optional[os.PathLike[str] | str]" = None, threads: Optional[int] = None) -> Dict[str, Any]:
    """The paper's Section 6 (Tables 1 and 2, the comparison samplers' constants), as
    ``selftrig reproduce`` computes it: ``table1`` and ``table2`` (each with ``csv``,
    ``markdown``, ``text``, ``scenario``) and ``baselines``; with ``out``, every file of
    ``selftrig reproduce --out DIR`` is written there (Figures 1-6 as SVG and PNG
    included). ``frame(...)`` of the CSV gives a DataFrame: ``pandas.read_csv(io.StringIO(r["table1"]["csv"]))``."""
    return _selftrig.reproduce(os.fspath(out) if out is not None else None, check_threads(threads))


def _progress(enabled: bool, total: int):
    """A tqdm bar and the callback that moves it, or ``(None, None)``."""
    if not enabled:
        return None, None
    try:
        from tqdm.auto import tqdm
    except ImportError:
        return None, None
    bar = tqdm(total=total, unit="run")

    def update(done: int) -> None:
        bar.update(done - bar.n)

    return bar, update


def linear(
    A: Any,
    B: Any = None,
    K: Any = None,
    *,
    name: str = "linear",
    states: Optional[Sequence[str]] = None,
    inputs: Optional[Sequence[str]] = None,
    parameters: Optional[Dict[str, Dict[str, Any]]] = None,
    initial_conditions: Optional[Dict[str, Any]] = None,
    strategies: Optional[List[Dict[str, Any]]] = None,
    simulation: Optional[Dict[str, Any]] = None,
    disturbances: Optional[Dict[str, Any]] = None,
    disturbance_inputs: Optional[Dict[str, Sequence[Any]]] = None,
) -> Scenario:
    """A scenario for ``xdot = A x + B u`` with ``u = -K x``.

    ``A``, ``B``, ``K`` are array-likes (numpy arrays, nested lists); ``A`` may instead be a
    ``control.StateSpace`` (python-control), whose ``A`` and ``B`` are used, with the gain
    as the second argument: ``linear(sys, K)``. An entry may be a string or a sympy
    expression naming a parameter (``"a"``, ``2*a``): declare it in ``parameters``
    (``{"a": {"nominal": 1, "actual": 1.5, "range": [0.5, 2]}}``) to make it uncertain; the
    controller then uses the nominal value. ``disturbance_inputs`` maps each disturbance name
    to its column (added to ``xdot``). The rest of the schema comes as keyword arguments
    (defaults: the unit sphere with 10 points, continuous control and a periodic sampler of
    10 ms, horizon 10 s).

    An entry that is a number but not finite raises :class:`selftrig.ScenarioError` naming it
    (``A[1][0] is NaN``; ``key`` is ``A[1][0]``).
    """
    if hasattr(A, "A") and hasattr(A, "B") and K is None:
        A, B, K = A.A, A.B, B
    elif hasattr(A, "A") and hasattr(A, "B"):
        raise TypeError("linear(sys, K): give the gain as the second argument")
    A, B, K = _matrix(A, "A"), _matrix(B, "B"), _matrix(K, "K")
    dist = dict(disturbance_inputs or {})
    entries = [("A", A), ("B", B), ("K", K)]
    for what, M in entries:
        for i, row in enumerate(M):
            for j, v in enumerate(row):
                _finite_entry(v, f"{what}[{i}][{j}]", what)
    for w, col in dist.items():
        for i, v in enumerate(col):
            _finite_entry(v, f"disturbance_inputs[{w!r}][{i}]", f"disturbance_inputs[{w!r}]")
    n, m = len(A), len(B[0]) if B else 0
    if any(len(r) != n for r in A) or len(B) != n or len(K) != m or any(len(r) != n for r in K):
        raise ValueError(f"shapes: A must be {n}x{n}, B {n}xm and K mxn (got B {len(B)}x{m}, K {len(K)}x{len(K[0]) if K else 0})")
    xs = list(states) if states is not None else [f"x{i + 1}" for i in range(n)]
    us = list(inputs) if inputs is not None else [f"u{j + 1}" for j in range(m)]
    dynamics = []
    for i in range(n):
        terms = [_term(A[i][j], xs[j]) for j in range(n)] + [_term(B[i][j], us[j]) for j in range(m)]
        terms += [_term(col[i], w) for w, col in dist.items()]
        dynamics.append(_sum(terms))
    law = [_sum([_term(_neg(K[j][i]), xs[i]) for i in range(n)]) for j in range(m)]
    model: Dict[str, Any] = {"states": xs, "inputs": us, "dynamics": dynamics}
    if dist:
        model["disturbances"] = list(dist)
    if parameters:
        model["parameters"] = parameters
    doc: Dict[str, Any] = {
        "name": name,
        "model": model,
        "controller": {"law": law},
        "simulation": simulation or {"horizon": 10.0},
        "initial_conditions": initial_conditions or {"sphere": {"radius": 1.0, "count": 10}},
        "strategy": strategies
        or [{"name": "continuous", "kind": "continuous"}, {"name": "periodic 10 ms", "kind": "periodic", "period": 0.01}],
    }
    if disturbances:
        doc["disturbances"] = disturbances
    return Scenario.from_dict(doc, name=f"{name}.toml")


def _finite_entry(v: Any, key: str, what: str) -> None:
    """Refuses an entry of an argument of :func:`linear` that is a number but not finite,
    naming the argument and the index (``A[1][0] is NaN``)."""
    bad = _non_finite(v)
    if bad is not None:
        message = f"{key} is {bad}: every entry of {what} must be a finite number or an expression"
        raise _error("selftrig.linear", key, message, text=f"selftrig.linear: {message}")


def _matrix(M: Any, what: str) -> List[List[Any]]:
    if M is None:
        raise ValueError(f"{what} is needed")
    if hasattr(M, "tolist"):
        M = M.tolist()
    rows = [list(r) if isinstance(r, (list, tuple)) or hasattr(r, "__iter__") and not isinstance(r, str) else [r] for r in M]
    return rows


def _neg(v: Any) -> Any:
    if isinstance(v, str):
        return f"-({v})"
    return -v


def _term(coef: Any, var: str) -> Optional[str]:
    """``coef*var`` as text (``None`` for a zero coefficient)."""
    if isinstance(coef, str) or not isinstance(coef, (int, float)) and not hasattr(coef, "__float__"):
        return f"({expression(coef)})*{var}"
    try:
        c = float(coef)
    except TypeError:
        return f"({expression(coef)})*{var}"
    if c == 0.0:
        return None
    if c == 1.0:
        return var
    if c == -1.0:
        return f"-{var}"
    return f"{c!r}*{var}"


def _sum(terms: Sequence[Optional[str]]) -> str:
    kept = [t for t in terms if t is not None]
    if not kept:
        return "0"
    out = kept[0]
    for t in kept[1:]:
        out += f" - {t[1:]}" if t.startswith("-") else f" + {t}"
    return out
