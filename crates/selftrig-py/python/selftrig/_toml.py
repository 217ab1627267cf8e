"""A small TOML writer for scenario documents (dicts of the scenario schema).

The schema needs only tables, arrays, strings, booleans and numbers, so this is a few dozen
lines rather than a dependency. Top-level lists of tables (``strategy``) become arrays of
tables (``[[strategy]]``); sub-dicts become ``[a.b]`` tables; lists of dicts below the top
level become inline arrays of inline tables (``profile = [{ from = 7.4, ... }]``).
"""

from __future__ import annotations

import json
import math
import numbers
import re
from typing import Any, List

_BARE_KEY = re.compile(r"^[A-Za-z0-9_-]+$")


def _key(k: str) -> str:
    return k if _BARE_KEY.match(k) else json.dumps(k, ensure_ascii=False)


def _value(v: Any, where: str) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, numbers.Integral):
        return str(int(v))
    if isinstance(v, numbers.Real):
        f = float(v)
        if math.isnan(f):
            return "nan"
        if math.isinf(f):
            return "inf" if f > 0 else "-inf"
        return repr(f)
    if isinstance(v, str):
        return json.dumps(v, ensure_ascii=False)
    if isinstance(v, dict):
        inner = ", ".join(f"{_key(k)} = {_value(x, f'{where}.{k}')}" for k, x in v.items() if x is not None)
        return "{ " + inner + " }" if inner else "{}"
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_value(x, f"{where}[{i}]") for i, x in enumerate(v)) + "]"
    raise TypeError(f"`{where}`: cannot write a {type(v).__name__} to TOML")


def _is_table(v: Any) -> bool:
    return isinstance(v, dict)


def _is_table_array(v: Any) -> bool:
    return isinstance(v, (list, tuple)) and len(v) > 0 and all(isinstance(x, dict) for x in v)


def _table(lines: List[str], path: List[str], d: dict, top: bool) -> None:
    for k, v in d.items():
        if v is None or _is_table(v) or (top and _is_table_array(v)):
            continue
        lines.append(f"{_key(k)} = {_value(v, '.'.join(path + [k]))}")
    for k, v in d.items():
        if _is_table(v):
            lines.append("")
            lines.append("[" + ".".join(_key(p) for p in path + [k]) + "]")
            _table(lines, path + [k], v, top=False)
    if top:
        for k, v in d.items():
            if _is_table_array(v):
                for item in v:
                    lines.append("")
                    lines.append(f"[[{_key(k)}]]")
                    _table(lines, [k], item, top=False)


def dumps(doc: dict) -> str:
    """The TOML text of a scenario document."""
    lines: List[str] = []
    _table(lines, [], doc, top=True)
    return "\n".join(lines).lstrip("\n") + "\n"
