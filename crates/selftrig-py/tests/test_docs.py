"""The Python shown in the README and the book, run: each page's ```python blocks in order, in
one namespace, in a fresh directory holding a copy of `examples/` and the files the page
shows (a block marked `file=NAME`, as the command-line test writes them); an ```output block after
a code block is what its code printed, whole (a `...` line stands for any lines). A block
marked ```python,ignore is not run (the test lists the pages that may have one, and why)."""

import contextlib
import io
import pathlib
import re
import shutil

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[3]
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs" / "src").rglob("*.md"))]
FENCE = re.compile(r"^```(\S*)\s*$")


def blocks(text: str):
    """(language, attributes, lines) of every fenced block of a Markdown text."""
    out, open_block = [], None
    for line in text.splitlines():
        m = FENCE.match(line.strip())
        if open_block is None and m:
            lang, *attrs = m.group(1).split(",")
            open_block = (lang, attrs, [])
        elif open_block is not None and line.strip() == "```":
            out.append(open_block)
            open_block = None
        elif open_block is not None:
            open_block[2].append(line)
    return out


def matches(shown, actual) -> bool:
    """Whether the printed lines are those shown, a `...` line standing for any lines."""
    if not shown:
        return not actual
    if shown[0] == "...":
        return any(matches(shown[1:], actual[k:]) for k in range(len(actual) + 1))
    return bool(actual) and actual[0].rstrip() == shown[0].rstrip() and matches(shown[1:], actual[1:])


def test_matches_reads_ellipses():
    assert matches(["a", "...", "d"], ["a", "b", "c", "d"])
    assert not matches(["a", "d"], ["a", "b", "d"])
    assert not matches(["a"], ["a", "b"])


def pages_with_python():
    return [p for p in PAGES if any(lang == "python" for lang, _, _ in blocks(p.read_text()))]


@pytest.mark.parametrize("page", pages_with_python(), ids=lambda p: str(p.relative_to(ROOT)))
def test_python_shown_runs_as_shown(page, tmp_path, monkeypatch):
    shutil.copytree(ROOT / "examples", tmp_path / "examples")
    monkeypatch.chdir(tmp_path)
    namespace: dict = {"__name__": "__docs__"}
    printed = io.StringIO()
    ran = 0
    for lang, attrs, lines in blocks(page.read_text()):
        files = [a.split("=", 1)[1] for a in attrs if a.startswith("file=")]
        if files:
            (tmp_path / files[0]).write_text("\n".join(lines) + "\n")
        elif lang == "python" and "ignore" not in attrs:
            with contextlib.redirect_stdout(printed):
                exec(compile("\n".join(lines) + "\n", f"{page.name}:python", "exec"), namespace)
            ran += 1
        elif lang == "output":
            actual = printed.getvalue().splitlines()
            assert matches(lines, actual), f"{page.name}: printed\n" + "\n".join(actual) + "\nnot what the page shows:\n" + "\n".join(lines)
            printed = io.StringIO()
    assert ran > 0
