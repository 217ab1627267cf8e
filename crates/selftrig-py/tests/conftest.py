"""Shared fixtures: the repository root and the `selftrig` binary the results are compared
with (built by `cargo test` or `cargo build`; SELFTRIG_BIN overrides)."""

import json
import os
import pathlib
import subprocess

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[3]


def _binary() -> pathlib.Path:
    if os.environ.get("SELFTRIG_BIN"):
        return pathlib.Path(os.environ["SELFTRIG_BIN"])
    for profile in ("debug", "release"):
        p = ROOT / "target" / profile / "selftrig"
        if p.exists():
            return p
    raise RuntimeError("no selftrig binary: run `cargo build --bin selftrig` first (or set SELFTRIG_BIN)")


@pytest.fixture(scope="session")
def root() -> pathlib.Path:
    return ROOT


@pytest.fixture(scope="session")
def cli():
    """Runs the binary in the repository root; returns (exit code, stdout, stderr)."""
    exe = _binary()

    def run(*args: str):
        o = subprocess.run([str(exe), *args], cwd=ROOT, capture_output=True, text=True)
        return o.returncode, o.stdout, o.stderr

    return run


@pytest.fixture(scope="session")
def cli_json(cli):
    def run(*args: str):
        code, out, err = cli(*args)
        assert code == 0, err
        return json.loads(out)

    return run


@pytest.fixture(autouse=True)
def in_root(monkeypatch):
    """Tests name files relative to the repository root, as the README's commands do."""
    monkeypatch.chdir(ROOT)
