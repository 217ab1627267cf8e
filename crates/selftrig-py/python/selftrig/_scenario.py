"""Scenarios: loading, building from Python data (sympy expressions welcome), running."""

from __future__ import annotations

import copy
import json
import math
import numbers
import os
import re
from typing import Any, Callable, Dict, List, Optional, Sequence, Tuple

from . import _selftrig, _toml
from ._documents import (
    CertifyReport,
    CheckReport,
    DesignReport,
    GeneratedCode,
    GlobalReport,
    LyapunovReport,
    TimingReport,
    TrafficReport,
    TuneGlobalReport,
    TuneReport,
    VerifyReport,
)
from ._results import Results

# sympy's printer names that differ from the scenario syntax.
_RENAMES = [
    (re.compile(r"\bAbs\("), "abs("),
    (re.compile(r"\bMax\("), "max("),
    (re.compile(r"\bMin\("), "min("),
    (re.compile(r"\bE\b"), "exp(1)"),
]


def expression(e: Any) -> str:
    """The scenario-syntax text of an expression.

    Parameters
    ----------
    e : str, number or sympy expression
        A string is taken as it is; any other object through ``str()``, with ``**`` read as a
        power (``^``) and sympy's ``Abs``, ``Max``, ``Min``, ``E`` renamed.

    Returns
    -------
    str
        The expression's text.

    Raises
    ------
    TypeError
        For a boolean, which is not an expression.

    Examples
    --------
    >>> import selftrig, sympy
    >>> x = sympy.Symbol("x")
    >>> selftrig.expression(sympy.Abs(x)**2 - 3*x)
    '-3*x + abs(x)^2'
    """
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


def _float_or_none(v: Optional[float]) -> Optional[float]:
    """``float(v)``, ``None`` for ``None``; a boolean is a ``TypeError``."""
    if isinstance(v, bool):
        raise TypeError(f"expected a number, got {v!r}")
    return None if v is None else float(v)


def floats(v: Optional[Sequence[float]]) -> Optional[List[float]]:
    """``[float(x) for x in v]``, ``None`` for ``None`` (a corner of a box region); a boolean
    is a ``TypeError``."""
    if v is None:
        return None
    if isinstance(v, (str, bytes)) or any(isinstance(x, bool) for x in v):
        raise TypeError(f"expected a sequence of numbers, got {v!r}")
    return [float(x) for x in v]


def check_threads(threads: Optional[int]) -> Optional[int]:
    """``threads`` as every function of the package takes it: ``None`` (all cores) or a
    positive integer; anything else is a ``ValueError``."""
    if threads is not None and (isinstance(threads, bool) or not isinstance(threads, int) or threads < 1):
        raise ValueError(f"threads must be a positive integer or None, got {threads!r}")
    return threads


class Scenario:
    """A scenario: a plant, its controller and disturbances, simulation settings, initial
    conditions and the sampling strategies to compare (the schema of the command line's TOML
    files).

    Build one with :meth:`load`, :meth:`from_toml`, :meth:`example`, :meth:`from_dict` or
    :func:`selftrig.linear`, not with the constructor. It is validated when built.

    Parameters
    ----------
    text : str
        The scenario's TOML text.
    file : str
        The file name used in messages.
    files : dict of str to str, optional
        The files the scenario reads (a region table), by the name it gives them, when they are
        not to be read from disk (a scenario merged from shards).

    Raises
    ------
    selftrig.ScenarioError
        Naming the file, the key and the line and column of what is wrong.

    Examples
    --------
    >>> import selftrig
    >>> sc = selftrig.Scenario.example("rigid-body")
    >>> sc
    Scenario('rigid-body', 3 strategies, 25 initial conditions)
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
        """Read a scenario file (TOML).

        Parameters
        ----------
        path : str or os.PathLike
            The file.

        Returns
        -------
        Scenario
            The scenario, its :attr:`file` the path.

        Raises
        ------
        FileNotFoundError
            When there is no such file.
        selftrig.SelftrigError
            When it cannot be read.
        selftrig.ScenarioError
            When it is not a valid scenario.

        Examples
        --------
        >>> import selftrig
        >>> selftrig.Scenario.load("examples/rigid-body.toml").name
        'rigid-body'
        """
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
        """A scenario from TOML text.

        Parameters
        ----------
        text : str
            The TOML text.
        name : str, default "<string>"
            The file name used in error messages.

        Returns
        -------
        Scenario
            The scenario.

        Raises
        ------
        selftrig.ScenarioError
            When the text is not a valid scenario (with the line and column in it).

        Examples
        --------
        >>> import selftrig
        >>> text = selftrig.Scenario.example("rigid-body").to_toml()
        >>> selftrig.Scenario.from_toml(text, "copy.toml").file
        'copy.toml'
        """
        return cls(text, name)

    @classmethod
    def example(cls, name: str = "rigid-body") -> "Scenario":
        """A built-in scenario.

        Parameters
        ----------
        name : str, default "rigid-body"
            ``rigid-body`` (the paper's Table 1), ``rigid-body-disturbed`` (Table 2),
            ``rigid-body-robustness`` (for :meth:`verify`), and the others the command line's
            ``selftrig example`` lists.

        Returns
        -------
        Scenario
            The scenario, its file name ``NAME.toml``.

        Raises
        ------
        ValueError
            For a name that is not a built-in scenario (the message lists them).

        Examples
        --------
        >>> import selftrig
        >>> selftrig.Scenario.example("rigid-body-disturbed").name
        'rigid-body-disturbed'
        """
        text = _selftrig.example(name)
        if text is None:
            names = ", ".join(n for n, _ in _selftrig.examples())
            raise ValueError(f"no built-in scenario `{name}`; there are: {names}")
        return cls(text, f"{name}.toml")

    @classmethod
    def from_dict(cls, d: Dict[str, Any], name: str = "<dict>") -> "Scenario":
        """A scenario from a dict that mirrors the TOML schema key for key.

        Parameters
        ----------
        d : dict
            The document. Expressions (``model.dynamics``, ``controller.law``,
            ``strategy[i].gamma``, ``strategy[i].nu`` entries) may be strings or any object whose
            ``str()`` is an expression once ``**`` is read as a power: sympy expressions work as
            they are.
        name : str, default "<dict>"
            The file name used in error messages.

        Returns
        -------
        Scenario
            The scenario.

        Raises
        ------
        selftrig.ScenarioError
            Naming the key in ``d`` (``simulation.horizon``, ``strategy[1].nu[0]``), with no line
            or column (``line`` and ``column`` are ``None``).

        Examples
        --------
        >>> import selftrig
        >>> sc = selftrig.Scenario.from_dict({
        ...     "name": "scalar",
        ...     "model": {"states": ["x"], "inputs": ["u"], "dynamics": ["u"]},
        ...     "controller": {"law": ["-2*x"]},
        ...     "simulation": {"horizon": 1.0},
        ...     "initial_conditions": {"points": [[1.0]]},
        ...     "strategy": [{"name": "continuous", "kind": "continuous"}],
        ... })
        >>> sc.states, sc.strategies
        (['x'], ['continuous'])
        """
        text, paths = _toml.dumps_with_paths(_expressions(d, name))
        try:
            return cls(text, name)
        except _selftrig.ScenarioError as e:
            # The TOML text is generated: an error names the key of the dict, not a line.
            raise _from_document(e, name, paths) from None

    # ---------------------------------------------------------------- views
    def to_toml(self) -> str:
        """The scenario's TOML text.

        Returns
        -------
        str
            Exactly what :meth:`from_toml` reads back.

        Examples
        --------
        >>> import selftrig
        >>> selftrig.Scenario.example("rigid-body").to_toml().startswith("#")
        True
        """
        return self._text

    @property
    def name(self) -> str:
        """The scenario's ``name``.

        Examples
        --------
        >>> import selftrig
        >>> selftrig.Scenario.example("rigid-body").name
        'rigid-body'
        """
        return str(self._info["name"])

    @property
    def file(self) -> str:
        """The file name used in messages.

        Examples
        --------
        >>> import selftrig
        >>> selftrig.Scenario.example("rigid-body").file
        'rigid-body.toml'
        """
        return self._file

    @property
    def files(self) -> Optional[Dict[str, str]]:
        """The files the scenario reads (a region table), by the name it gives them, when it carries
        them (a scenario merged from shards); ``None`` when they are read from disk.

        Examples
        --------
        >>> import selftrig
        >>> selftrig.Scenario.example("rigid-body").files is None
        True
        """
        return None if self._files is None else dict(self._files)

    @property
    def states(self) -> List[str]:
        """State names, in order.

        Examples
        --------
        >>> import selftrig
        >>> selftrig.Scenario.example("rigid-body").states
        ['x1', 'x2', 'x3']
        """
        return list(self._info["states"])

    @property
    def inputs(self) -> List[str]:
        """Input names, in order.

        Examples
        --------
        >>> import selftrig
        >>> selftrig.Scenario.example("rigid-body").inputs
        ['u1', 'u2']
        """
        return list(self._info["inputs"])

    @property
    def strategies(self) -> List[str]:
        """Strategy names, in order.

        Examples
        --------
        >>> import selftrig
        >>> selftrig.Scenario.example("rigid-body").strategies[0]
        'continuous'
        """
        return [n for n, _ in self._info["strategies"]]

    @property
    def initial_conditions(self) -> List[List[float]]:
        """The initial conditions, in run order.

        Examples
        --------
        >>> import selftrig
        >>> len(selftrig.Scenario.example("rigid-body").initial_conditions)
        25
        """
        return [list(x) for x in self._info["initial_conditions"]]

    def check(self) -> CheckReport:
        """What the scenario holds (it is valid, or it would not have been built).

        Returns
        -------
        CheckReport
            Name, states, inputs, disturbances, parameters, strategies (name and kind), the number
            of initial conditions, the horizon, and ``text``, what ``selftrig check`` prints.

        Raises
        ------
        selftrig.SelftrigError
            Only on an internal error.

        Examples
        --------
        >>> import selftrig
        >>> c = selftrig.Scenario.example("rigid-body").check()
        >>> c.parameters[0]["name"], c.horizon
        ('eta', 15.0)
        """
        i = self._info
        return CheckReport.from_dict({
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
        })

    # ---------------------------------------------------------------- design tools
    def design(
        self,
        radius: float,
        certificate: "Optional[os.PathLike[str] | str]" = None,
        seed: int = 1,
        d_max: bool = False,
        delay: Optional[float] = None,
        losses: Optional[int] = None,
    ) -> DesignReport:
        """The document of ``selftrig design --radius R --format json``.

        ``L`` of Lemma 1 (sampled lower estimate and rigorous upper bound over
        ``|x| <= radius``), ``M1`` and ``M2`` (simulation estimates, or ``M1`` proven by a
        Lyapunov certificate), ``tau_star`` and each robust strategy's tuning rule (8). A scenario
        with a ``[network]`` gets the delay report at its bounds without asking.

        Parameters
        ----------
        radius : float
            The region ``|x| <= radius``.
        certificate : str or os.PathLike, optional
            A Lyapunov certificate file of ``selftrig lyapunov --format json``: ``M1`` proven.
        seed : int, default 1
            The seed of the sampled estimates.
        d_max : bool, default False
            ``--d-max``: add each robust strategy's ``network``, with ``d_max``, the largest delay
            its tuning tolerates on ``|x| <= radius`` by the delay-aware rule.
        delay : float, optional
            ``--delay D`` [s]: also check the delay-aware rule at ``D``.
        losses : int, optional
            ``--losses M``: allow ``M`` consecutive lost packets.

        Returns
        -------
        DesignReport
            The document (:meth:`DesignReport.to_dict` is the command line's JSON).

        Raises
        ------
        TypeError
            When ``delay`` is a boolean.
        selftrig.SelftrigError
            When a constant cannot be computed, or ``delay`` or ``losses`` are out of range.

        Examples
        --------
        >>> import selftrig
        >>> r = selftrig.linear([[0.0]], [[1.0]], [[2.0]]).design(radius=1.0)
        >>> round(r.L_lower, 6), r.L_upper >= r.L_lower
        (2.0, True)
        """
        cert = os.fspath(certificate) if certificate is not None else None
        if isinstance(delay, bool):
            raise TypeError("delay is a delay bound in seconds; d_max=True asks for the largest tolerated delay")
        at = float(delay) if delay is not None else None
        m = int(losses) if losses is not None else None
        return DesignReport.from_dict(json.loads(_selftrig.design(self._text, self._file, float(radius), int(seed), cert, bool(d_max), at, m)))

    def design_global(
        self,
        radii: Optional[Sequence[float]] = None,
        radius_max: Optional[float] = None,
        radius_min: Optional[float] = None,
        grid: int = 8,
        delta: Optional[float] = None,
        max_boxes: int = 200_000,
        tol: float = 0.05,
        seed: int = 1,
    ) -> GlobalReport:
        """The document of ``selftrig design --global --format json``: Theorem 3's ``Lhat(r)``.

        On a grid ``r_1 < ... < r_n``, cell ``(r_{i-1}, r_i]`` gets ``Lhat_i``, a rigorous bound
        of ``L`` of Lemma 1 over the ball the state reaches within one interval from
        ``|x_k| <= r_i``. Give the grid as ``radii``, or as ``radius_max`` with ``grid`` (and
        ``radius_min``).

        Parameters
        ----------
        radii : sequence of float, optional
            The radii, increasing (``--radii``).
        radius_max : float, optional
            The largest radius of a geometric grid (``--radius-max``).
        radius_min : float, optional
            Its smallest radius (default ``radius_max / 2^(grid - 1)``).
        grid : int, default 8
            The number of radii of a geometric grid (1 to 64).
        delta : float, optional
            ``delta`` of the claim ``Lhat |x_k - x| <= delta`` (default: the first robust
            strategy's).
        max_boxes : int, default 200000
            Budget of boxes of each branch and bound.
        tol : float, default 0.05
            Relative tolerance of each branch and bound.
        seed : int, default 1
            The seed of the samples.

        Returns
        -------
        GlobalReport
            The document: ``delta``, ``l_origin`` and the ``cells``.

        Raises
        ------
        ValueError
            When both ``radii`` and ``radius_max`` are given, ``radius_min`` without
            ``radius_max``, or ``grid`` is not a positive integer.
        selftrig.SelftrigError
            With the command line's message: no grid, no ``delta``, a grid that is not increasing,
            a plant the bounds do not cover.

        Examples
        --------
        >>> import selftrig
        >>> g = selftrig.linear([[0.0]], [[1.0]], [[2.0]]).design_global(radii=[0.5, 1.0], delta=0.5)
        >>> [round(c["rho"], 6) for c in g.cells]
        [0.75, 1.25]
        """
        if radii is not None and radius_max is not None:
            raise ValueError("give either radii or radius_max (with grid and radius_min), not both")
        if radius_min is not None and radius_max is None:
            raise ValueError("radius_min is the smallest radius of a geometric grid: it needs radius_max")
        for what, v in (("grid", grid), ("max_boxes", max_boxes), ("seed", seed)):
            if isinstance(v, bool) or not isinstance(v, int) or v < (1 if what == "grid" else 0):
                raise ValueError(f"{what} must be a {'positive' if what == 'grid' else 'non-negative'} integer, got {v!r}")
        rs = None if radii is None else [float(r) for r in radii]
        doc = _selftrig.design_global(
            self._text, self._file, rs, _float_or_none(radius_max), _float_or_none(radius_min), grid,
            _float_or_none(delta), max_boxes, float(tol), seed,
        )
        return GlobalReport.from_dict(json.loads(doc))

    def tune_global(
        self,
        delta: float,
        h_max: float,
        nu0: Optional[float] = None,
        strategy: Optional[str] = None,
        radii: Optional[Sequence[float]] = None,
        radius_max: Optional[float] = None,
        radius_min: Optional[float] = None,
        grid: int = 8,
        max_boxes: int = 200_000,
        tol: float = 0.05,
    ) -> TuneGlobalReport:
        """The document of ``selftrig tune --global --format json``: functional ``nu(r)`` for
        Theorem 3's rule (15), with the command line's text report.

        On the grid of :meth:`design_global`, ``nu1(r) = Lhat(r)``, ``nu2(r) = c_i r`` on each
        cell (``c_i`` the smallest that meets the rule), ``nu3`` from ``h_max``.

        Parameters
        ----------
        delta : float
            ``delta`` of the claim ``Lhat |x_k - x| <= delta``.
        h_max : float
            The longest interval [s] (at ``x_k = 0``).
        nu0 : float, optional
            ``nu0`` (default ``0.15 delta``).
        strategy : str, optional
            The name of the printed ``[[strategy]]`` block, and the robust strategy whose
            constants are read.
        radii : sequence of float, optional
            The radii, increasing (``--radii``).
        radius_max : float, optional
            The largest radius of a geometric grid (``--radius-max``).
        radius_min : float, optional
            Its smallest radius.
        grid : int, default 8
            The number of radii of a geometric grid.
        max_boxes : int, default 200000
            Budget of boxes of each branch and bound.
        tol : float, default 0.05
            Relative tolerance of each branch and bound.

        Returns
        -------
        TuneGlobalReport
            The document (``tuning``, ``strategy_block``) and ``text``.

        Raises
        ------
        ValueError
            When both ``radii`` and ``radius_max`` are given, or ``grid`` is not a positive
            integer.
        selftrig.SelftrigError
            With the command line's message: no grid, a rule no ``nu`` meets, a plant the
            bounds do not cover.

        Examples
        --------
        >>> import selftrig
        >>> t = selftrig.linear([[0.0]], [[1.0]], [[2.0]]).tune_global(delta=0.5, h_max=0.1, radii=[0.5, 1.0])
        >>> len(t.tuning["cells"]), t.strategy_block.startswith("[[strategy]]")
        (2, True)
        """
        if radii is not None and radius_max is not None:
            raise ValueError("give either radii or radius_max (with grid and radius_min), not both")
        if isinstance(grid, bool) or not isinstance(grid, int) or grid < 1:
            raise ValueError(f"grid must be a positive integer, got {grid!r}")
        rs = None if radii is None else [float(r) for r in radii]
        doc, text = _selftrig.tune_global(
            self._text, self._file, float(delta), float(h_max), _float_or_none(nu0), strategy, rs,
            _float_or_none(radius_max), _float_or_none(radius_min), grid, max_boxes, float(tol),
        )
        return TuneGlobalReport.from_dict(json.loads(doc), text=text)

    def codegen(
        self,
        strategy: str,
        lang: str = "c",
        prefix: str = "st",
        precision: str = "double",
        certificate: "Optional[os.PathLike[str] | str]" = None,
        out: "Optional[os.PathLike[str] | str]" = None,
    ) -> GeneratedCode:
        """The files of ``selftrig codegen``: the controller and the strategy's sampler (or
        rule) as C99 or a ``no_std`` Rust crate.

        Parameters
        ----------
        strategy : str
            The strategy's name.
        lang : {"c", "rust"}, default "c"
            The language.
        prefix : str, default "st"
            The prefix of every name (C) or the crate's name (Rust).
        precision : {"double", "single"}, default "double"
            ``single`` writes ``float`` code and measures its error against double precision.
        certificate : path-like, optional
            The JSON of ``selftrig certify --format json``, whose claim the headers quote.
        out : path-like, optional
            A directory to write the files into, all or nothing, as the command line does.

        Returns
        -------
        GeneratedCode
            The files by name, byte for byte the command line's, and in single precision the
            line on its measured error.

        Raises
        ------
        ValueError
            When ``lang`` or ``precision`` is not one of its values.
        FileNotFoundError
            When ``certificate`` does not exist.
        selftrig.SelftrigError
            With the command line's message: an unknown strategy, a kind that needs the model
            online, a bad prefix or certificate, a directory that cannot be written.

        Examples
        --------
        >>> import selftrig
        >>> g = selftrig.Scenario.example("rigid-body").codegen("robust self-triggered")
        >>> sorted(g.files), "double st_next_interval" in g.files["st.h"]
        (['st.c', 'st.h'], True)
        """
        cert = None
        if certificate is not None:
            with open(certificate, encoding="utf-8") as f:
                cert = (os.fspath(certificate), f.read())
        files, note = _selftrig.codegen(
            self._text, self._file, strategy, lang, prefix, precision, cert, None if out is None else os.fspath(out),
        )
        return GeneratedCode(files=dict(files), single_precision=note or None)

    def lyapunov(self, radius: float, degree: int = 4) -> LyapunovReport:
        """The document of ``selftrig lyapunov --radius R --degree N --format json``.

        A sum-of-squares Lyapunov certificate ``V`` of the scenario's continuous-time closed loop
        over ``|x| <= radius``, for polynomial models. The solver is there only in a build of the
        package with the cargo feature ``sos``:
        ``MATURIN_PEP517_ARGS="--features sos" pip install ./crates/selftrig-py``.

        Parameters
        ----------
        radius : float
            The region ``|x| <= radius``.
        degree : int, default 4
            The degree of ``V`` in ``x`` (even, at least 2).

        Returns
        -------
        LyapunovReport
            The document, with ``text`` (the command line's report) and ``certified`` (whether
            the certificate passed its check: the command line then exits 0).

        Raises
        ------
        ValueError
            When ``degree`` is not a non-negative integer.
        selftrig.SelftrigError
            For a radius or degree out of range, a model that is not polynomial (naming the
            expression), a failed search, or a build without the solver (saying how to get one).

        Examples
        --------
        >>> import selftrig
        >>> sc = selftrig.linear([[0.0, 1.0], [-1.0, -1.0]], [[0.0], [1.0]], [[1.0, 0.0]])
        >>> try:
        ...     r = sc.lyapunov(radius=1.0, degree=2)
        ... except selftrig.SelftrigError as e:  # a build without the solver
        ...     ok = "--features sos" in str(e)
        ... else:
        ...     ok = r.certified
        >>> ok
        True
        """
        if isinstance(degree, bool) or not isinstance(degree, int) or degree < 0:
            raise ValueError(f"degree must be an even integer of at least 2, got {degree!r}")
        doc, text, certified = _selftrig.lyapunov(self._text, self._file, float(radius), degree)
        return LyapunovReport.from_dict(json.loads(doc), text=text, certified=certified)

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
    ) -> TuneReport:
        """The document of ``selftrig tune --format json``: ``nu`` for Theorem 1.

        ``nu1 = L``, ``nu3`` from ``h_max`` and the smallest ``nu2`` the tuning rule (8) allows for
        ``delta``; constants not given are read from the robust ``strategy`` (the first by
        default), a ``certificate``, or computed over ``|x| <= radius``, each with its source in
        the document. A scenario with a ``[network]`` is tuned for its bounds unless ``delay`` and
        ``losses`` are given.

        Parameters
        ----------
        delta : float
            The threshold of the tuning rule.
        h_max : float
            The longest interval [s].
        nu0 : float, optional
            ``nu0`` (default ``0.15 delta``).
        L, M1, M2 : float, optional
            The constants, when given (``--L``, ``--M1``, ``--M2``).
        radius : float, optional
            The region over which missing constants are computed.
        strategy : str, optional
            The robust strategy whose constants are read.
        certificate : str or os.PathLike, optional
            A Lyapunov certificate file: ``M1`` proven.
        delay : float, optional
            Tune for the delay-aware rule at this delay [s] (with ``radius``).
        losses : int, optional
            At most this many consecutive lost packets.

        Returns
        -------
        TuneReport
            The document (``nu``, the constants and their ``sources``, the ``strategy_block``).

        Raises
        ------
        selftrig.SelftrigError
            When a constant is missing or not usable, or no ``nu2`` meets the rule.

        Examples
        --------
        >>> import selftrig
        >>> t = selftrig.Scenario.example("rigid-body-robustness").tune(delta=2.8, h_max=0.2116, nu0=0.42, M1=1.0)
        >>> t.nu[0], t.satisfied
        (0.42, True)
        """
        cert = os.fspath(certificate) if certificate is not None else None
        d = float(delay) if delay is not None else None
        m = int(losses) if losses is not None else None
        doc = _selftrig.tune(self._text, self._file, float(delta), float(h_max), nu0, L, M1, M2, radius, strategy, cert, d, m)
        return TuneReport.from_dict(json.loads(doc))

    def verify(self, samples: int = 8, paths: int = 4, seed: int = 1, threads: Optional[int] = None) -> VerifyReport:
        """The document of ``selftrig verify --format json``.

        Each strategy's claim checked at every instant of the dense output, over the corners of
        the parameter range, ``samples`` seeded interior points and ``paths`` seeded time-varying
        paths.

        Parameters
        ----------
        samples : int, default 8
            Seeded interior parameter points besides the corners.
        paths : int, default 4
            Seeded piecewise-constant parameter paths (``time_varying`` parameters).
        seed : int, default 1
            The seed.
        threads : int, optional
            Worker threads (default: all cores).

        Returns
        -------
        VerifyReport
            The document; ``ok``: every check held (the command line then exits 0).

        Raises
        ------
        ValueError
            When ``threads`` is not a positive integer or ``None``.
        selftrig.SelftrigError
            When the checks cannot be run.

        Examples
        --------
        >>> import selftrig
        >>> selftrig.linear([[0.0]], [[1.0]], [[2.0]]).verify(samples=1, paths=1).ok
        True
        """
        doc, _ = _selftrig.verify_doc(self._text, self._file, int(samples), int(paths), int(seed), check_threads(threads))
        return VerifyReport.from_dict(json.loads(doc))

    def certify(
        self,
        radius: Optional[float] = None,
        strategy: Optional[str] = None,
        max_boxes: int = 200_000,
        seed: int = 1,
        order: int = 4,
        threads: Optional[int] = None,
        delay: Optional[float] = None,
        losses: Optional[int] = None,
        lower: Optional[Sequence[float]] = None,
        upper: Optional[Sequence[float]] = None,
    ) -> CertifyReport:
        """The document of ``selftrig certify --radius R --format json`` (or ``--lower L
        --upper U``).

        Each strategy's claim proved by validated integration for every ``x_k`` with
        ``|x_k| <= radius`` (or in the box ``lower <= x_k <= upper``), every parameter in its
        range and every disturbance in its bounds (``verdict``: ``proved``, ``refuted`` with a
        simulated ``witness``, or ``undecided`` with the proved fraction).

        Parameters
        ----------
        radius : float, optional
            The region ``|x_k| <= radius`` (give it, or ``lower`` and ``upper``).
        strategy : str, optional
            Only this strategy.
        max_boxes : int, default 200000
            Budget of boxes of each proof.
        seed : int, default 1
            The seed of the witnesses' search.
        order : int, default 4
            The order of the Taylor models.
        threads : int, optional
            Worker threads (default: all cores).
        delay : float, optional
            Prove over this delay [s] (default: the scenario's ``[network]``).
        losses : int, optional
            And this many consecutive lost packets.
        lower : sequence of float, optional
            Instead of the ball, the box ``lower <= x_k <= upper``: its lower corner, one value
            per state in the scenario's order.
        upper : sequence of float, optional
            The box's upper corner.

        Returns
        -------
        CertifyReport
            The document, with ``text`` (the command line's report) and ``all_proved`` (whether
            it would exit 0).

        Raises
        ------
        TypeError
            When ``delay`` is a boolean.
        ValueError
            When ``threads`` is not a positive integer or ``None``.
        selftrig.SelftrigError
            When the proofs cannot be run (naming why), or the region is not a ball or a box
            (naming the option and the state).

        Examples
        --------
        >>> import selftrig
        >>> sc = selftrig.linear([[-1.0]], [[1.0]], [[1.0]], strategies=[{"name": "h", "kind": "homogeneous",
        ...     "alpha": 0.0, "tau_star": 0.05, "rule": "relative", "c": 0.5}])
        >>> r = sc.certify(radius=1.0)
        >>> r.strategies[0]["verdict"], r.all_proved
        ('proved', True)
        >>> sc.certify(lower=[0.5], upper=[2.0]).all_proved
        True
        """
        if isinstance(delay, bool):
            raise TypeError("delay is a delay bound in seconds")
        doc, text, proved = _selftrig.certify(
            self._text, self._file, None if radius is None else float(radius), strategy, int(max_boxes), int(seed), int(order),
            check_threads(threads), None if delay is None else float(delay), None if losses is None else int(losses), self._files,
            floats(lower), floats(upper),
        )
        return CertifyReport.from_dict(json.loads(doc), text=text, all_proved=proved)

    def certify_timing(
        self,
        radius: Optional[float] = None,
        rule: Optional[str] = None,
        strategy: Optional[str] = None,
        bisections: Optional[int] = None,
        cap: float = 1.0,
        order: int = 4,
        threads: Optional[int] = None,
        lower: Optional[Sequence[float]] = None,
        upper: Optional[Sequence[float]] = None,
        grid: Optional[Sequence[int]] = None,
    ) -> TimingReport:
        """The document of ``selftrig certify --timing --radius R --format json`` (or
        ``--lower L --upper U``, with ``--grid N``).

        The certified timing table of an event rule over the partition of ``|x_k| <= radius``
        (``bisections`` of each orthant) or of the box ``lower <= x_k <= upper``, or over the
        cells of ``grid``: each box's ``tau_lo`` and ``tau_hi``, the boxes ``left_out`` with
        why.

        Parameters
        ----------
        radius : float, optional
            The region ``|x_k| <= radius`` (give it, or ``lower`` and ``upper``).
        rule : str, optional
            ``"lebesgue:D"`` or ``"relative:C"`` (default: the claim of ``strategy``, or of the
            only strategy with one).
        strategy : str, optional
            The strategy whose claim is the rule.
        bisections : int, optional
            Bisections of each orthant (default 9); with ``grid``, the most bisections of a
            cell's pieces where nothing is proved (default 4).
        cap : float, default 1.0
            The longest time searched [s].
        order : int, default 4
            The order of the Taylor models.
        threads : int, optional
            Worker threads (default: all cores).
        lower : sequence of float, optional
            Instead of the ball, the box ``lower <= x_k <= upper``: its lower corner, one value
            per state in the scenario's order.
        upper : sequence of float, optional
            The box's upper corner.
        grid : sequence of int, optional
            With ``lower`` and ``upper``: the cells, one positive count per state; the table's
            boxes are the cells in row-major order (the first state's index slowest), each
            certified whole.

        Returns
        -------
        TimingReport
            The document, with ``text`` (the command line's report).

        Raises
        ------
        ValueError
            When ``threads`` is not a positive integer or ``None``.
        selftrig.SelftrigError
            When no rule is given or found, or the table cannot be built.

        Examples
        --------
        >>> import selftrig
        >>> t = selftrig.linear([[0.0]], [[1.0]], [[2.0]]).certify_timing(radius=1.0, rule="relative:0.5", bisections=2)
        >>> [(r["lower"], r["upper"]) for r in t.timing["regions"]][:2]
        [([-1.0], [-0.75]), ([-0.75], [-0.5])]
        >>> g = selftrig.linear([[0.0]], [[1.0]], [[2.0]]).certify_timing(lower=[0.5], upper=[1.0], grid=[2], rule="lebesgue:0.1")
        >>> [(r["lower"], r["upper"]) for r in g.timing["regions"]]
        [([0.5], [0.75]), ([0.75], [1.0])]
        """
        doc, text = _selftrig.certify_timing(
            self._text, self._file, None if radius is None else float(radius), rule, strategy,
            None if bisections is None else int(bisections), float(cap), int(order), check_threads(threads), self._files,
            floats(lower), floats(upper), None if grid is None else [int(n) for n in grid],
        )
        return TimingReport.from_dict(json.loads(doc), text=text)

    def traffic(
        self,
        strategy: str,
        depth: int = 1,
        kind: Optional[str] = None,
        radius: Optional[float] = None,
        bisections: int = 4,
        cap: float = 1.0,
    ) -> TrafficReport:
        """The document of ``selftrig traffic --strategy NAME --format json``.

        ``kind="petc"`` (the default for a ``petc`` strategy): the regions of a ``petc`` strategy
        on a linear loop by their next ``depth`` inter-sample times, in periods: ``regions`` (each
        ``k`` and ``status``: ``reachable`` with a simulated ``witness``, ``unreachable`` with its
        S-procedure ``certificate``, or ``undecided``), ``transitions``, ``undecided``, ``average``
        and ``model``. ``kind="timing"`` (the default for an ``event`` strategy): the cells of
        ``|x_k| <= radius``, each with its certified ``tau_lo``, ``tau_hi``, ``window`` and
        simulated ``witness``, and ``transitions`` to the cells the next sample can fall in.

        Parameters
        ----------
        strategy : str
            The strategy's name.
        depth : int, default 1
            The depth of the regions (``petc``).
        kind : {"petc", "timing"}, optional
            The abstraction (default: by the strategy's kind).
        radius : float, optional
            The region of the cells (``timing``: needed).
        bisections : int, default 4
            Bisections of each orthant (``timing``).
        cap : float, default 1.0
            The longest time an ``event`` rule's timing is searched for [s].

        Returns
        -------
        TrafficReport
            The document.

        Raises
        ------
        TypeError
            When ``depth`` is not an integer.
        ValueError
            When ``depth`` is below 1, ``bisections`` negative or ``kind`` unknown.
        selftrig.SelftrigError
            A strategy the abstraction does not cover, a loop that is not linear (``petc``), a
            missing ``radius`` (``timing``).

        Examples
        --------
        >>> import selftrig
        >>> sc = selftrig.linear([[0.0, 1.0], [-2.0, 3.0]], [[0.0], [1.0]], [[2.5, 4.0]],
        ...     strategies=[{"name": "petc", "kind": "petc", "period": 0.05, "heartbeat": 20,
        ...                  "rule": "relative", "c": 0.3}])
        >>> t = sc.traffic("petc")
        >>> t.period, {r["status"] for r in t.regions} >= {"reachable"}
        (0.05, True)
        """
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
        return TrafficReport.from_dict(json.loads(doc))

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
        """The traffic model of :meth:`traffic` as ``selftrig traffic --format F`` writes it.

        Parameters
        ----------
        strategy : str
            The strategy's name.
        format : {"uppaal", "dot", "text"}, default "uppaal"
            UPPAAL's XML (one timed automaton), a Graphviz digraph, or the report.
        depth, kind, radius, bisections, cap
            As for :meth:`traffic`.

        Returns
        -------
        str
            The export, byte for byte the command line's.

        Raises
        ------
        ValueError
            For an unknown ``format``, or ``depth`` below 1.
        selftrig.SelftrigError
            As for :meth:`traffic`.

        Examples
        --------
        >>> import selftrig
        >>> sc = selftrig.linear([[0.0, 1.0], [-2.0, 3.0]], [[0.0], [1.0]], [[2.5, 4.0]],
        ...     strategies=[{"name": "petc", "kind": "petc", "period": 0.05, "heartbeat": 20,
        ...                  "rule": "relative", "c": 0.3}])
        >>> sc.traffic_export("petc", format="dot").startswith("digraph")
        True
        """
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

        The GIL is released while the Rust engine runs; Ctrl-C stops it between runs.

        Parameters
        ----------
        threads : int, optional
            Worker threads (default: all cores).
        trajectories : bool, default False
            Keep the sampling instants and sampled states of every run.
        dt : float, optional
            Also keep ``x(t)`` and ``u(t)`` on a grid of step ``dt`` from the integrator's dense
            output (implies ``trajectories``).
        progress : bool, default False
            A tqdm bar, when tqdm is installed.

        Returns
        -------
        Results
            The same numbers as ``selftrig run``.

        Raises
        ------
        KeyboardInterrupt
            On Ctrl-C.
        ValueError
            When ``threads`` is not a positive integer or ``None``.
        selftrig.SelftrigError
            When the batch cannot be run.

        Examples
        --------
        >>> import selftrig
        >>> res = selftrig.linear([[0.0]], [[1.0]], [[2.0]]).run()
        >>> res.strategies
        ['continuous', 'periodic 10 ms']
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
        """Run shard ``index`` of ``count`` (1-based) of the batch, as ``selftrig run --shard I/N``.

        The jobs (strategy x parameter case x initial condition, in the order of a full run) are
        cut into ``count`` contiguous slices balanced by expected work. The GIL is released and
        Ctrl-C honoured as in :meth:`run`.

        Parameters
        ----------
        index : int
            The shard, from 1.
        count : int
            The number of shards.
        threads : int, optional
            As for :meth:`run`.

        Returns
        -------
        str
            The text of the shard's ``runs.jsonl`` (a header with the scenario, then one line per
            run in job order, exact floats), for :func:`selftrig.merge`.

        Raises
        ------
        TypeError
            When ``index`` or ``count`` is not an integer.
        selftrig.SelftrigError
            For a shard out of range.

        Examples
        --------
        >>> import selftrig
        >>> sc = selftrig.linear([[0.0]], [[1.0]], [[2.0]])
        >>> merged = selftrig.merge([sc.run_shard(i, 2) for i in (1, 2)])
        >>> merged.to_json() == sc.run().to_json()
        True
        """
        for what, v in (("index", index), ("count", count)):
            if isinstance(v, bool) or not isinstance(v, int):
                raise TypeError(f"shard {what} must be an integer, got {v!r}")
        return _selftrig.run_shard(self._text, self._file, index, count, check_threads(threads), self._files)

def merge(texts: Sequence[str], names: Optional[Sequence[str]] = None) -> Results:
    """The results of a full batch from the ``runs.jsonl`` texts of all its shards, in any order.

    Parameters
    ----------
    texts : sequence of str
        The shards' texts (:meth:`Scenario.run_shard`, or the files of ``selftrig run --shard
        I/N --out DIR``).
    names : sequence of str, optional
        Names of the texts in errors.

    Returns
    -------
    Results
        Equal to ``Scenario.run()`` of the scenario the shards carry, to the last bit (no
        trajectories).

    Raises
    ------
    TypeError
        When ``texts`` is one string.
    selftrig.SelftrigError
        A missing, doubled or incomplete shard, or one of another scenario or program version,
        with the message of ``selftrig merge``.

    Examples
    --------
    >>> import selftrig
    >>> sc = selftrig.linear([[0.0]], [[1.0]], [[2.0]])
    >>> selftrig.merge([sc.run_shard(1, 1)]).summary_csv() == sc.run().summary_csv()
    True
    """
    if isinstance(texts, str):
        raise TypeError("merge takes a list of shard texts, not one string")
    raw = _selftrig.merge_shards(list(texts), None if names is None else [str(n) for n in names])
    return Results(raw, _merged_scenario(raw))


def _merged_scenario(raw: Dict[str, Any]) -> Scenario:
    """The scenario that merged shards carry, with the files they carry."""
    return Scenario(raw["source"], f"{json.loads(raw['document'])['scenario']}.toml", raw["files"] or None)


def reproduce(out: "Optional[os.PathLike[str] | str]" = None, threads: Optional[int] = None) -> Dict[str, Any]:
    """The paper's Section 6 (Tables 1 and 2, the comparison samplers' constants), as
    ``selftrig reproduce`` computes it.

    Parameters
    ----------
    out : str or os.PathLike, optional
        A directory: every file of ``selftrig reproduce --out DIR`` is written there (Figures
        1-6 as SVG and PNG included).
    threads : int, optional
        Worker threads (default: all cores).

    Returns
    -------
    dict
        ``table1`` and ``table2`` (each with ``csv``, ``markdown``, ``text``, ``scenario``) and
        ``baselines``.

    Raises
    ------
    ValueError
        When ``threads`` is not a positive integer or ``None``.
    selftrig.SelftrigError
        When a file cannot be written.

    Examples
    --------
    >>> import io, pandas, selftrig
    >>> r = selftrig.reproduce()  # doctest: +SKIP
    >>> len(pandas.read_csv(io.StringIO(r["table1"]["csv"])))  # doctest: +SKIP
    8
    """
    return _selftrig.reproduce(os.fspath(out) if out is not None else None, check_threads(threads))


def _progress(enabled: bool, total: int) -> "Tuple[Any, Optional[Callable[[int], None]]]":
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

    An entry of ``A``, ``B``, ``K`` may be a string or a sympy expression naming a parameter
    (``"a"``, ``2*a``): declare it in ``parameters`` to make it uncertain; the controller then
    uses the nominal value. The rest of the schema comes as keyword arguments (defaults: the
    unit sphere with 10 points, continuous control and a periodic sampler of 10 ms, horizon
    10 s).

    Parameters
    ----------
    A : array_like or control.StateSpace
        The state matrix (``n x n``), or a python-control system whose ``A`` and ``B`` are used,
        with the gain as the second argument: ``linear(sys, K)``.
    B : array_like
        The input matrix (``n x m``).
    K : array_like
        The gain (``m x n``).
    name : str, default "linear"
        The scenario's name.
    states, inputs : sequence of str, optional
        Their names (default ``x1..``, ``u1..``).
    parameters : dict, optional
        ``{"a": {"nominal": 1, "actual": 1.5, "range": [0.5, 2]}}``.
    initial_conditions, strategies, simulation, disturbances : optional
        The sections of the schema.
    disturbance_inputs : dict of str to sequence, optional
        Each disturbance's column (added to ``xdot``).

    Returns
    -------
    Scenario
        The scenario.

    Raises
    ------
    ValueError
        For matrices of inconsistent shapes.
    TypeError
        For ``linear(sys, B, K)``.
    selftrig.ScenarioError
        For an entry that is a number but not finite (``A[1][0] is NaN``; ``key`` is
        ``A[1][0]``), or an invalid section.

    Examples
    --------
    >>> import selftrig
    >>> sc = selftrig.linear([[0.0, 1.0], [0.0, 0.0]], [[0.0], [1.0]], [[1.0, 2.0]])
    >>> sc.to_toml().splitlines()[5]
    'dynamics = ["x2", "u1"]'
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
