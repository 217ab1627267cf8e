"""The sampling formulas of the paper, vectorised over numpy arrays of ``r = |x_k|`` and
computed by the ``no_std`` Rust core (no Python loop).

Equation numbers are the paper's (Tiberi & Johansson): Proposition 1 is (7), Theorem 1's
tuning rule (8) and its sampler (9).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Optional, Sequence

import numpy as np

from . import _selftrig


def _r(r, name: str = "r") -> "tuple[np.ndarray, tuple]":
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


def _out(b: bytes, shape: tuple) -> np.ndarray:
    out = np.frombuffer(b, dtype=np.float64).reshape(shape).copy()
    return out if shape else float(out)


def robust_interval(r, nu: Sequence[float]):
    """Theorem 1's interval (9): ``h(r) = (1/nu1) ln(1 + nu0/(nu2 r + nu3))``, for every
    ``r`` (a number or an array, ``r >= 0``: a negative ``r`` raises ``ValueError``);
    ``nu = [nu0, nu1, nu2, nu3]``, each ``> 0``."""
    a, shape = _r(r)
    return _out(_selftrig.robust_interval(a.tobytes(), [float(v) for v in nu]), shape)


def lebesgue_interval(r, L: float, M1: float, M2: float, delta: float, wbar: float = 0.0):
    """Proposition 1's interval (7): ``h(r) = (1/L) ln(1 + delta/(M1 r + M2 wbar))``
    (``r >= 0``, as for :func:`robust_interval`)."""
    a, shape = _r(r)
    return _out(_selftrig.lebesgue_interval(a.tobytes(), L, M1, M2, delta, wbar), shape)


@dataclass(frozen=True)
class TuningRule:
    """Theorem 1's tuning rule (8), ``max_r (M1 r + M2 wbar) L [(1 + nu0/(nu2 r + nu3))^(L/nu1) - 1]``.

    ``value`` is the largest value found (the supremum within 1e-12 relative, unless
    ``upper`` says otherwise), ``upper`` a certified upper bound of the supremum, ``argmax``
    where it is reached (``inf`` when it is the limit ``r -> inf``), and ``satisfied`` is
    ``value <= delta`` (``None`` when no ``delta`` was given)."""

    value: float
    upper: float
    argmax: float
    satisfied: Optional[bool]


def tuning_rule(nu: Sequence[float], L: float, M1: float, M2: float = 0.0, wbar: float = 0.0, delta: Optional[float] = None) -> TuningRule:
    """The supremum of Theorem 1's tuning rule (8) for ``nu`` (certified branch and bound)."""
    value, upper, argmax, sat = _selftrig.tuning_rule_max([float(v) for v in nu], L, M1, M2, wbar, float("inf") if delta is None else delta)
    return TuningRule(value, upper, argmax, sat if delta is not None else None)


def tuning_rule_values(r, nu: Sequence[float], L: float, M1: float, M2: float = 0.0, wbar: float = 0.0):
    """The left-hand side of the tuning rule (8) at every ``r`` (before the maximum;
    ``r >= 0``, as for :func:`robust_interval`)."""
    a, shape = _r(r)
    return _out(_selftrig.tuning_rule_values(a.tobytes(), [float(v) for v in nu], L, M1, M2, wbar), shape)


__all__ = ["robust_interval", "lebesgue_interval", "tuning_rule", "tuning_rule_values", "TuningRule"]
