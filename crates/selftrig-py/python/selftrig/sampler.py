"""The sampling formulas of the paper, vectorised over numpy arrays of ``r = |x_k|`` and
computed by the ``no_std`` Rust core (no Python loop).

Equation numbers are the paper's (Tiberi & Johansson): Proposition 1 is (7), Theorem 1's
tuning rule (8) and its sampler (9).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt
from numpy.typing import ArrayLike

from . import _selftrig


def _r(r: "ArrayLike", name: str = "r") -> "Tuple[npt.NDArray[np.float64], Tuple[int, ...]]":
    """``r`` (``|x_k|``, a norm) as a contiguous float64 array and its shape; a negative
    entry raises ``ValueError`` naming the argument (NaN passes through, as NaN)."""
    a = np.asarray(r, dtype=np.float64)
    negative = a < 0
    if np.any(negative):
        if a.ndim == 0:
            where = name
        else:
            where = f"{name}[{', '.join(str(int(i)) for i in np.argwhere(negative)[0])}]"
        raise ValueError(f"{name} is |x_k|, a norm, and must not be negative: {where} = {float(a[negative].flat[0])!r}")
    return np.ascontiguousarray(a), a.shape


def _out(b: bytes, shape: Tuple[int, ...]) -> "Union[float, npt.NDArray[np.float64]]":
    out = np.frombuffer(b, dtype=np.float64).reshape(shape).copy()
    return out if shape else float(out)


def robust_interval(r: "ArrayLike", nu: Sequence[float]) -> "Union[float, npt.NDArray[np.float64]]":
    """Theorem 1's interval (9): ``h(r) = (1/nu1) ln(1 + nu0/(nu2 r + nu3))``.

    Parameters
    ----------
    r : float or array_like
        ``|x_k|``, at least 0.
    nu : sequence of float
        ``[nu0, nu1, nu2, nu3]``, each positive.

    Returns
    -------
    float or numpy.ndarray
        ``h(r)`` [s], of the shape of ``r``.

    Raises
    ------
    ValueError
        For a negative ``r`` (naming its index).
    selftrig.SelftrigError
        For a ``nu`` that is not four positive numbers.

    Examples
    --------
    >>> import math, selftrig
    >>> h = selftrig.sampler.robust_interval([0.0, 1.0], nu=[0.42, 61.1945, 10.0, 1e-6])
    >>> bool(abs(h[1] - math.log(1 + 0.42 / (10.0 + 1e-6)) / 61.1945) < 1e-15)
    True
    """
    a, shape = _r(r)
    return _out(_selftrig.robust_interval(a.tobytes(), [float(v) for v in nu]), shape)


def lebesgue_interval(r: "ArrayLike", L: float, M1: float, M2: float, delta: float, wbar: float = 0.0) -> "Union[float, npt.NDArray[np.float64]]":
    """Proposition 1's interval (7): ``h(r) = (1/L) ln(1 + delta/(M1 r + M2 wbar))``.

    Parameters
    ----------
    r : float or array_like
        ``|x_k|``, at least 0.
    L, M1, M2 : float
        The constants of Lemma 1 and of the loop.
    delta : float
        The threshold.
    wbar : float, default 0.0
        The disturbance bound.

    Returns
    -------
    float or numpy.ndarray
        ``h(r)`` [s], of the shape of ``r``.

    Raises
    ------
    ValueError
        For a negative ``r``.
    selftrig.SelftrigError
        For constants out of range.

    Examples
    --------
    >>> import math, selftrig
    >>> h = selftrig.sampler.lebesgue_interval(1.0, L=2.0, M1=1.0, M2=0.0, delta=0.5)
    >>> h == math.log(1.5) / 2.0
    True
    """
    a, shape = _r(r)
    return _out(_selftrig.lebesgue_interval(a.tobytes(), L, M1, M2, delta, wbar), shape)


@dataclass(frozen=True)
class TuningRule:
    """Theorem 1's tuning rule (8),
    ``max_r (M1 r + M2 wbar) L [(1 + nu0/(nu2 r + nu3))^(L/nu1) - 1]``.

    Parameters
    ----------
    value : float
        The largest value found (the supremum within 1e-12 relative, unless ``upper`` says
        otherwise).
    upper : float
        A certified upper bound of the supremum.
    argmax : float
        Where it is reached (``inf`` when it is the limit ``r -> inf``).
    satisfied : bool or None
        ``value <= delta`` (``None`` when no ``delta`` was given).

    Examples
    --------
    >>> import selftrig
    >>> t = selftrig.sampler.TuningRule(value=1.0, upper=1.0, argmax=2.0, satisfied=True)
    >>> t.satisfied
    True
    """

    value: float
    upper: float
    argmax: float
    satisfied: Optional[bool]


def tuning_rule(nu: Sequence[float], L: float, M1: float, M2: float = 0.0, wbar: float = 0.0, delta: Optional[float] = None) -> TuningRule:
    """The supremum of Theorem 1's tuning rule (8) for ``nu`` (certified branch and bound).

    Parameters
    ----------
    nu : sequence of float
        ``[nu0, nu1, nu2, nu3]``.
    L, M1 : float
        The constants.
    M2, wbar : float, default 0.0
        The disturbance gain and bound.
    delta : float, optional
        The threshold: ``satisfied`` says whether the supremum is at most ``delta``.

    Returns
    -------
    TuningRule
        The supremum, its certified bound, where it is reached, and the verdict.

    Raises
    ------
    selftrig.SelftrigError
        For constants out of range.

    Examples
    --------
    >>> import selftrig
    >>> t = selftrig.sampler.tuning_rule([0.42, 61.1945, 10.0, 1e-6], L=61.1945, M1=1.0, delta=2.8)
    >>> t.satisfied, t.value <= t.upper
    (True, True)
    """
    value, upper, argmax, sat = _selftrig.tuning_rule_max([float(v) for v in nu], L, M1, M2, wbar, float("inf") if delta is None else delta)
    return TuningRule(value, upper, argmax, sat if delta is not None else None)


def tuning_rule_values(
    r: "ArrayLike", nu: Sequence[float], L: float, M1: float, M2: float = 0.0, wbar: float = 0.0
) -> "Union[float, npt.NDArray[np.float64]]":
    """The left-hand side of the tuning rule (8) at every ``r`` (before the maximum).

    Parameters
    ----------
    r : float or array_like
        ``|x_k|``, at least 0.
    nu : sequence of float
        ``[nu0, nu1, nu2, nu3]``.
    L, M1 : float
        The constants.
    M2, wbar : float, default 0.0
        The disturbance gain and bound.

    Returns
    -------
    float or numpy.ndarray
        The values, of the shape of ``r``.

    Raises
    ------
    ValueError
        For a negative ``r``.
    selftrig.SelftrigError
        For constants out of range.

    Examples
    --------
    >>> import selftrig
    >>> selftrig.sampler.tuning_rule_values(0.0, [0.42, 61.1945, 10.0, 1e-6], L=61.1945, M1=1.0)
    0.0
    """
    a, shape = _r(r)
    return _out(_selftrig.tuning_rule_values(a.tobytes(), [float(v) for v in nu], L, M1, M2, wbar), shape)


__all__ = ["robust_interval", "lebesgue_interval", "tuning_rule", "tuning_rule_values", "TuningRule"]
