"""Typed results: the JSON documents of the command line as frozen dataclasses.

Each class has one field per top-level key of its document (nested values stay plain
dicts and lists, as JSON gives them), some have extra fields that the document has not (the
text report, a verdict), and every one has ``to_dict()``, the document as the command line
writes it with ``--format json``. One generic constructor, :meth:`Document.from_dict`, builds
each of them from its document.
"""

from __future__ import annotations

import copy
import dataclasses
from dataclasses import dataclass, field
from typing import Any, Dict, List, Mapping, Optional, Type, TypeVar

D = TypeVar("D", bound="Document")

#: ``metadata`` of a field that is not a key of the document (left out of ``to_dict()``).
EXTRA = {"extra": True}


@dataclass(frozen=True)
class Document:
    """Base of the typed documents: ``from_dict`` builds one from its JSON document,
    ``to_dict`` gives the document back.

    Examples
    --------
    >>> import selftrig
    >>> doc = {"ok": True, "scenario": "s", "strategies": []}
    >>> r = selftrig.VerifyReport.from_dict(doc)
    >>> r.ok, r.to_dict() == doc
    (True, True)
    """

    _doc: Dict[str, Any] = field(init=False, repr=False, compare=False)

    @classmethod
    def from_dict(cls: Type[D], doc: Mapping[str, Any], **extra: Any) -> D:
        """The typed document of a JSON document (as ``json.load`` reads the command line's
        ``--format json`` output).

        Parameters
        ----------
        doc : mapping
            The document: every key a field of the class.
        **extra
            The fields that are not keys of the document (``text``, a verdict).

        Returns
        -------
        Document
            An instance of the class; its fields are copies of the document's values.

        Raises
        ------
        TypeError
            When ``doc`` has a key the class has no field for, or lacks a key it needs.

        Examples
        --------
        >>> import selftrig
        >>> selftrig.GlobalReport.from_dict({"cells": [], "delta": 1.0, "l_origin": 2.0}).delta
        1.0
        """
        keys = {f.name for f in dataclasses.fields(cls) if f.init and not f.metadata.get("extra")}
        unknown = sorted(set(doc) - keys)
        if unknown:
            raise TypeError(f"{cls.__name__}: the document has keys that are not fields: {', '.join(unknown)}")
        out = cls(**{k: copy.deepcopy(v) for k, v in doc.items()}, **extra)
        object.__setattr__(out, "_doc", copy.deepcopy(dict(doc)))
        return out

    def to_dict(self) -> Dict[str, Any]:
        """The document, as the command line writes it with ``--format json``.

        Returns
        -------
        dict
            A fresh copy (changing it changes nothing here).

        Examples
        --------
        >>> import selftrig
        >>> selftrig.VerifyReport.from_dict({"ok": False, "scenario": "s", "strategies": []}).to_dict()
        {'ok': False, 'scenario': 's', 'strategies': []}
        """
        return copy.deepcopy(self._doc)


@dataclass(frozen=True)
class DesignReport(Document):
    """The document of ``selftrig design --radius R --format json``
    (:meth:`selftrig.Scenario.design`).

    Attributes
    ----------
    radius, wbar : float
        The region ``|x| <= radius`` and the disturbance bound.
    L_lower, L_upper, L_gap, L_boxes, L_converged : float, float, float, int, bool
        ``L`` of Lemma 1: sampled lower estimate, rigorous upper bound, their relative gap, the
        boxes of the branch and bound and whether it reached its tolerance.
    L_lower_at, L_lower_eta : list of float
        Where the lower estimate is attained (state, parameters).
    L_fu, L_kappa_x : list of float
        ``[lower, upper]`` of ``L_{f,u}`` and ``L_{kappa,x}``.
    M1, M1_proven, M2 : float or None
        The overshoot estimate, ``M1`` of a Lyapunov certificate, the disturbance gain.
    M1_kind, M1_runs, M1_x0, M1_eta, M1_unstable : str, int, list, list, list
        How ``M1`` was found, over how many runs, its worst initial state and parameters, the
        runs that did not end ``ok``.
    M2_runs, M2_unstable : int or None, list
        The same for ``M2``.
    alpha, tau_star, tau_star_at : float or None, float or None, dict
        The homogeneous sampler's ``alpha`` and ``tau_star``, and where it is attained.
    drift : list of str
        Parameters the dynamics depend on directly (not only through ``u``).
    strategies : dict
        Each robust strategy's tuning check, by name.

    Examples
    --------
    >>> import selftrig
    >>> r = selftrig.linear([[0.0]], [[1.0]], [[2.0]]).design(radius=1.0)
    >>> r.L_upper >= r.L_lower > 0
    True
    """

    L_boxes: int
    L_converged: bool
    L_fu: List[float]
    L_gap: float
    L_kappa_x: List[float]
    L_lower: float
    L_lower_at: List[float]
    L_lower_eta: List[float]
    L_upper: float
    M1: Optional[float]
    M1_eta: List[float]
    M1_kind: str
    M1_proven: Optional[float]
    M1_runs: int
    M1_unstable: List[Dict[str, Any]]
    M1_x0: List[float]
    M2: Optional[float]
    M2_runs: Optional[int]
    M2_unstable: List[Dict[str, Any]]
    alpha: Optional[float]
    drift: List[str]
    radius: float
    strategies: Dict[str, Dict[str, Any]]
    tau_star: Optional[float]
    tau_star_at: Any
    wbar: float


@dataclass(frozen=True)
class TuneReport(Document):
    """The document of ``selftrig tune --format json`` (:meth:`selftrig.Scenario.tune`).

    Attributes
    ----------
    nu : list of float
        ``[nu0, nu1, nu2, nu3]`` of the robust sampler.
    L, M1, M2, wbar, delta, nu0 : float
        The constants the tuning used and the threshold.
    sources : list of str
        Where each constant came from.
    h_min, h_max : float
        The shortest and longest interval [s].
    h_mid : float or None
        The interval at the ultimate bound ``b``, when the strategy gives one.
    satisfied : bool
        Whether the tuning rule holds.
    tuning_value, tuning_upper : float
        The rule's supremum and its certified upper bound.
    strategy_block : str
        The ``[[strategy]]`` TOML block of the tuned sampler.
    network : dict or None
        The delay-aware rule's report (with ``delay``, ``losses`` or a ``[network]``).

    Examples
    --------
    >>> import selftrig
    >>> sc = selftrig.Scenario.example("rigid-body-robustness")
    >>> t = sc.tune(delta=2.8, h_max=0.2116, nu0=0.42, M1=1.0)
    >>> t.satisfied, t.nu[1] == t.L
    (True, True)
    """

    L: float
    M1: float
    M2: float
    delta: float
    h_max: float
    h_mid: Optional[float]
    h_min: float
    nu: List[float]
    nu0: float
    satisfied: bool
    sources: List[str]
    strategy_block: str
    tuning_upper: float
    tuning_value: float
    wbar: float
    network: Optional[Dict[str, Any]] = None


@dataclass(frozen=True)
class VerifyReport(Document):
    """The document of ``selftrig verify --format json`` (:meth:`selftrig.Scenario.verify`).

    Attributes
    ----------
    ok : bool
        Whether every check held (the command line then exits 0).
    scenario : str
        The scenario's name.
    strategies : list of dict
        Each strategy's check: ``name``, ``kind``, ``check``, ``held`` of ``runs``, ``ok``,
        ``note``, ``worst``.

    Examples
    --------
    >>> import selftrig
    >>> selftrig.VerifyReport.from_dict({"ok": True, "scenario": "s", "strategies": []}).ok
    True
    """

    ok: bool
    scenario: str
    strategies: List[Dict[str, Any]]


@dataclass(frozen=True)
class CheckReport(Document):
    """What :meth:`selftrig.Scenario.check` finds in a scenario (``text`` is what
    ``selftrig check`` prints; the command line has no JSON of it).

    Attributes
    ----------
    name : str
        The scenario's name.
    states, inputs, disturbances : list of str
        Their names, in order.
    parameters : list of dict
        Each parameter's ``name``, ``nominal``, ``actual`` and ``range``.
    strategies : list of dict
        Each strategy's ``name`` and ``kind``.
    initial_conditions : int
        How many there are.
    horizon : float
        The simulated time [s].
    text : str
        The report of ``selftrig check``.

    Examples
    --------
    >>> import selftrig
    >>> c = selftrig.Scenario.example("rigid-body").check()
    >>> c.states, c.initial_conditions
    (['x1', 'x2', 'x3'], 25)
    """

    name: str
    states: List[str]
    inputs: List[str]
    disturbances: List[str]
    parameters: List[Dict[str, Any]]
    strategies: List[Dict[str, str]]
    initial_conditions: int
    horizon: float
    text: str


@dataclass(frozen=True)
class CertifyReport(Document):
    """The document of ``selftrig certify --radius R --format json``
    (:meth:`selftrig.Scenario.certify`), with its text report.

    Attributes
    ----------
    scenario : str
        The scenario's name.
    radius : float or None
        The region ``|x_k| <= radius`` (``None`` for a box).
    lower : list of float or None
        The box ``lower <= x_k <= upper``'s lower corner (``None`` for the ball).
    upper : list of float or None
        The box's upper corner (``None`` for the ball).
    strategies : list of dict
        Each strategy's claim and ``verdict`` (``proved``, ``refuted`` with a ``witness``,
        ``undecided`` with the proved fraction).
    skipped : list of dict
        The strategies with no claim to prove, and why.
    network : dict or None
        The network the proofs model (with ``delay``, ``losses`` or a ``[network]``).
    text : str
        The command line's text report (not in ``to_dict()``).
    all_proved : bool
        Whether every claim was proved (the command line then exits 0; not in ``to_dict()``).

    Examples
    --------
    >>> import selftrig
    >>> sc = selftrig.linear([[-1.0]], [[1.0]], [[1.0]], strategies=[{"name": "h", "kind": "homogeneous",
    ...     "alpha": 0.0, "tau_star": 0.05, "rule": "relative", "c": 0.5}])
    >>> sc.certify(radius=1.0).all_proved
    True
    """

    scenario: str
    skipped: List[Dict[str, Any]]
    strategies: List[Dict[str, Any]]
    radius: Optional[float] = None
    lower: Optional[List[float]] = None
    upper: Optional[List[float]] = None
    network: Optional[Dict[str, Any]] = None
    text: str = field(default="", metadata=EXTRA)
    all_proved: bool = field(default=False, metadata=EXTRA)


@dataclass(frozen=True)
class TimingReport(Document):
    """The document of ``selftrig certify --timing --radius R --format json``
    (:meth:`selftrig.Scenario.certify_timing`), with its text report.

    Attributes
    ----------
    scenario : str
        The scenario's name.
    radius : float or None
        The region ``|x_k| <= radius`` (``None`` for a box).
    lower : list of float or None
        The box ``lower <= x_k <= upper``'s lower corner (``None`` for the ball).
    upper : list of float or None
        The box's upper corner (``None`` for the ball).
    grid : list of int or None
        The grid's counts, one a state (``None`` without a grid).
    seconds : float
        The time the proofs took.
    timing : dict
        The timing table: the rule and each box's ``tau_lo`` and ``tau_hi``.
    floor : float
        The shortest certified time over the boxes.
    origin : str
        How the rule was chosen.
    left_out : list of dict
        The boxes left out of the table, with why.
    text : str
        The command line's text report (not in ``to_dict()``).

    Examples
    --------
    >>> import selftrig
    >>> sc = selftrig.linear([[0.0]], [[1.0]], [[2.0]])
    >>> t = sc.certify_timing(radius=1.0, rule="relative:0.5", bisections=2)
    >>> len(t.timing["regions"]), t.timing["regions"][0]["lower"]
    (8, [-1.0])
    """

    floor: float
    left_out: List[Dict[str, Any]]
    origin: str
    scenario: str
    seconds: float
    timing: Dict[str, Any]
    radius: Optional[float] = None
    lower: Optional[List[float]] = None
    upper: Optional[List[float]] = None
    grid: Optional[List[int]] = None
    text: str = field(default="", metadata=EXTRA)


@dataclass(frozen=True)
class TrafficReport(Document):
    """The document of ``selftrig traffic --strategy NAME --format json``
    (:meth:`selftrig.Scenario.traffic`): a ``petc`` strategy's regions, or an ``event``
    strategy's timing cells.

    Attributes
    ----------
    strategy, kind : str
        The strategy and the abstraction: ``"petc"`` or ``"timing"``.
    period : float
        The check period [s] (``petc``).
    heartbeat, depth : int
        The longest interval in periods, and the depth of the regions.
    regions, transitions, undecided : list of dict
        The regions (or cells), the transitions between them and what is left undecided.
    average : dict
        The least and largest long-run average interval, with their cycles.
    model : str
        What the abstraction models.
    average_reachable, matrices : dict or None
        ``petc`` only: the averages over the reachable regions, the loop's matrices.
    radius, time_unit : float or None
        ``timing`` only: the region ``|x_k| <= radius`` and the unit of the cells' times.
    rule : str or None
        ``timing`` only: the event rule.

    Examples
    --------
    >>> import selftrig
    >>> sc = selftrig.linear([[0.0, 1.0], [-2.0, 3.0]], [[0.0], [1.0]], [[2.5, 4.0]],
    ...     strategies=[{"name": "petc", "kind": "petc", "period": 0.05, "heartbeat": 20,
    ...                  "rule": "relative", "c": 0.3}])
    >>> t = sc.traffic("petc")
    >>> t.kind, t.heartbeat
    ('petc', 20)
    """

    average: Dict[str, Any]
    depth: int
    heartbeat: int
    kind: str
    model: str
    period: float
    regions: List[Dict[str, Any]]
    strategy: str
    transitions: List[Dict[str, Any]]
    undecided: List[Any]
    average_reachable: Optional[Dict[str, Any]] = None
    matrices: Optional[Dict[str, Any]] = None
    radius: Optional[float] = None
    rule: Optional[str] = None
    time_unit: Optional[float] = None


@dataclass(frozen=True)
class GlobalReport(Document):
    """The document of ``selftrig design --global --format json``
    (:meth:`selftrig.Scenario.design_global`): Theorem 3's ``Lhat(r)`` on a grid of radii.

    Attributes
    ----------
    delta : float
        ``delta`` of the claim ``Lhat |x_k - x| <= delta``.
    l_origin : float
        ``L`` at the origin (a lower bound on every ball).
    cells : list of dict
        Each cell ``(r_prev, r]``: ``r``, ``rho`` (the ball reachable within one interval),
        ``l_inner``, ``l_sampled``, ``l_lower``, ``l_upper`` (``Lhat`` on the cell),
        ``boxes``, ``converged``.

    Examples
    --------
    >>> import selftrig
    >>> g = selftrig.linear([[0.0]], [[1.0]], [[2.0]]).design_global(radii=[1.0], delta=0.5)
    >>> g.l_origin, round(g.cells[0]["l_upper"], 9)
    (2.0, 2.0)
    """

    cells: List[Dict[str, Any]]
    delta: float
    l_origin: float

    def lhat(self, r: float) -> Optional[float]:
        """``Lhat(r)``: the bound of the cell that holds ``r``.

        Parameters
        ----------
        r : float
            A radius, ``|x_k|``.

        Returns
        -------
        float or None
            ``l_upper`` of the first cell whose ``r`` is at least ``r``; ``None`` beyond the
            grid (nothing is claimed there).

        Raises
        ------
        TypeError
            When ``r`` is not a number.

        Examples
        --------
        >>> import selftrig
        >>> g = selftrig.GlobalReport.from_dict({"delta": 1.0, "l_origin": 1.0, "cells": [
        ...     {"r": 1.0, "l_upper": 2.0}, {"r": 2.0, "l_upper": 3.0}]})
        >>> g.lhat(0.5), g.lhat(1.5), g.lhat(2.5)
        (2.0, 3.0, None)
        """
        r = float(r)
        return next((float(c["l_upper"]) for c in self.cells if r <= c["r"]), None)


@dataclass(frozen=True)
class LyapunovReport(Document):
    """The document of ``selftrig lyapunov --radius R --degree N --format json``
    (:meth:`selftrig.Scenario.lyapunov`): a sum-of-squares Lyapunov certificate of the
    continuous-time closed loop.

    Attributes
    ----------
    status : str
        ``"certified"`` or why not.
    radius : float
        The region ``|x| <= radius``.
    degree : int
        The degree of ``V`` in ``x``.
    c1, c2, c3, c4, decay_power : float
        ``c1 |x|^2 <= V <= c2 |x|^2``, ``dV/dt <= -c3 |x|^decay_power``, ``|dV/dx| <= c4 |x|``.
    M1 : float or None
        ``sqrt(c2 / c1)``, rounded up.
    loop, variables : str, list of str
        The loop certified and the variables of ``V``.
    parameter_ranges : list
        The parameter box.
    V : list of dict
        The terms of ``V``: ``coefficient`` and ``exponents``.
    reduced_directions : Any
        The directions removed by facial reduction.
    solver, solver_backoff, solver_c4, solver_c4_backoff : dict or None
        The solver's reports.
    proof, check : dict or None
        The rigorous proof and the sample check.
    text : str
        The command line's text report (not in ``to_dict()``).
    certified : bool
        Whether the certificate passed (the command line then exits 0; not in ``to_dict()``).

    Examples
    --------
    >>> import selftrig
    >>> doc = {"status": "certified", "radius": 1.0, "degree": 2, "M1": 1.0}
    >>> selftrig.LyapunovReport.from_dict(doc, certified=True).M1
    1.0
    """

    status: str
    radius: float
    degree: int
    c1: Optional[float] = None
    c2: Optional[float] = None
    c3: Optional[float] = None
    c4: Optional[float] = None
    decay_power: Optional[float] = None
    M1: Optional[float] = None
    loop: Any = None
    variables: Optional[List[str]] = None
    parameter_ranges: Any = None
    V: Optional[List[Dict[str, Any]]] = None
    reduced_directions: Any = None
    solver: Optional[Dict[str, Any]] = None
    solver_backoff: Optional[Dict[str, Any]] = None
    solver_c4: Optional[Dict[str, Any]] = None
    solver_c4_backoff: Optional[Dict[str, Any]] = None
    proof: Optional[Dict[str, Any]] = None
    check: Optional[Dict[str, Any]] = None
    text: str = field(default="", metadata=EXTRA)
    certified: bool = field(default=False, metadata=EXTRA)


@dataclass(frozen=True)
class TuneGlobalReport(Document):
    """The document of ``selftrig tune --global --format json``
    (:meth:`selftrig.Scenario.tune_global`): Theorem 3's functional ``nu(r)``, with its text.

    Attributes
    ----------
    tuning : dict
        ``nu0``, ``nu3``, ``m2``, ``wbar``, the ``cells`` (each ``r_lo``, ``r_hi``, ``lhat``,
        ``m1``, ``nu2_slope`` and the rule (15) at both ends), the ``lipschitz`` grid and the
        ``nu`` tables.
    strategy_block : str
        The ``[[strategy]]`` TOML block of the tuned sampler.
    text : str
        The command line's text report (not in ``to_dict()``).

    Examples
    --------
    >>> import selftrig
    >>> t = selftrig.TuneGlobalReport.from_dict({"tuning": {"nu0": 0.1}, "strategy_block": "[[strategy]]"})
    >>> t.tuning["nu0"], t.to_dict()["strategy_block"]
    (0.1, '[[strategy]]')
    """

    strategy_block: str
    tuning: Dict[str, Any]
    text: str = field(default="", metadata=EXTRA)


@dataclass(frozen=True)
class GeneratedCode:
    """What :meth:`selftrig.Scenario.codegen` generates: the files of ``selftrig codegen``.

    Parameters
    ----------
    files : dict of str to str
        The files by name.
    single_precision : str or None
        The line on the single-precision error, or ``None``.

    Attributes
    ----------
    files : dict of str to str
        Each file's name (relative to the output directory) and its text, byte for byte what
        the command line writes.
    single_precision : str or None
        In single precision, the line the command line prints on its error against double
        precision (measured, not proved); ``None`` in double precision.

    Examples
    --------
    >>> import selftrig
    >>> g = selftrig.GeneratedCode(files={"st.h": "", "st.c": ""}, single_precision=None)
    >>> sorted(g.files)
    ['st.c', 'st.h']
    """

    files: Dict[str, str]
    single_precision: Optional[str]
