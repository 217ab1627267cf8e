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
from typing import Any, Dict, List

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
    if hasattr(v, "tolist") and hasattr(v, "shape"):
        # A numpy array (a `Q` matrix, an initial condition): its nested lists.
        return _value(v.tolist(), where)
    raise TypeError(f"`{where}`: cannot write a {type(v).__name__} to TOML")


def _is_table(v: Any) -> bool:
    return isinstance(v, dict)


def _is_table_array(v: Any) -> bool:
    return isinstance(v, (list, tuple)) and len(v) > 0 and all(isinstance(x, dict) for x in v)


def _table(lines: List[str], paths: List[str], path: List[str], d: Dict[str, Any], top: bool, at: str = "") -> None:
    """Appends the lines of table ``d`` at ``path`` (``at``: its path as the dict is indexed,
    ``strategy[1]``), and to ``paths`` the path of what each line holds."""
    def under(k: str) -> str:
        return f"{at}.{k}" if at else k

    for k, v in d.items():
        if v is None or _is_table(v) or (top and _is_table_array(v)):
            continue
        lines.append(f"{_key(k)} = {_value(v, under(k))}")
        paths.append(under(k))
    for k, v in d.items():
        if _is_table(v):
            lines.append("")
            paths.append("")
            lines.append("[" + ".".join(_key(p) for p in path + [k]) + "]")
            paths.append(under(k))
            _table(lines, paths, path + [k], v, top=False, at=under(k))
    if top:
        for k, v in d.items():
            if _is_table_array(v):
                for i, item in enumerate(v):
                    lines.append("")
                    paths.append("")
                    lines.append(f"[[{_key(k)}]]")
                    paths.append(f"{k}[{i}]")
                    _table(lines, paths, [k], item, top=False, at=f"{k}[{i}]")


def dumps_with_paths(doc: Dict[str, Any]) -> "tuple[str, List[str]]":
    """The TOML text of a scenario document, and for each of its lines the path in ``doc``
    of what the line holds (``simulation.horizon``, ``strategy[1]`` for a table's header, ``""``
    for a blank line): what an error at a line of the text is about."""
    lines: List[str] = []
    paths: List[str] = []
    _table(lines, paths, [], doc, top=True)
    while lines and lines[0] == "":
        lines.pop(0)
        paths.pop(0)
    return "\n".join(lines) + "\n", paths


def dumps(doc: Dict[str, Any]) -> str:
    """The TOML text of a scenario document."""
    return dumps_with_paths(doc)[0]
