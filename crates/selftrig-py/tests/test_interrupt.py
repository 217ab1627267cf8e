"""Ctrl-C stops a long run promptly (between runs) and raises KeyboardInterrupt."""

import _thread
import signal
import threading
import time

import pytest

import selftrig


@pytest.fixture(autouse=True)
def sigint_raises():
    """Python's own SIGINT handler, whatever this process inherited: a runner started in the
    background of a shell without job control inherits SIGINT ignored, and then
    ``_thread.interrupt_main`` does nothing."""
    old = signal.signal(signal.SIGINT, signal.default_int_handler)
    yield
    signal.signal(signal.SIGINT, old)

LONG = """
name = "long"

[model]
states = ["x1", "x2", "x3"]
inputs = ["u1", "u2"]
dynamics = ["u1", "u2", "8*x1*x2"]

[controller]
law = ["-x1*x2 - 2*x2*x3 - x1 - x3", "2*x1*x2*x3 + 3*x3^2 - x2"]

[simulation]
horizon = 15.0

[initial_conditions]
ball = { radius = 1.0, count = 4000, seed = 3 }

[[strategy]]
name = "robust"
kind = "robust"
nu = [0.14, 61.1945, 3.3, 7.86]
"""


def test_keyboard_interrupt_is_prompt():
    sc = selftrig.Scenario.from_toml(LONG)
    timer = threading.Timer(0.5, _thread.interrupt_main)
    start = time.monotonic()
    timer.start()
    with pytest.raises(KeyboardInterrupt):
        sc.run(threads=1)
    elapsed = time.monotonic() - start
    timer.cancel()
    # 4,000 runs take minutes; the interrupt lands between runs of ~30 ms.
    assert elapsed < 5.0, elapsed


def test_keyboard_interrupt_stops_a_shard():
    sc = selftrig.Scenario.from_toml(LONG)
    timer = threading.Timer(0.5, _thread.interrupt_main)
    start = time.monotonic()
    timer.start()
    with pytest.raises(KeyboardInterrupt):
        sc.run_shard(1, 2, threads=1)
    elapsed = time.monotonic() - start
    timer.cancel()
    # Its 2,000 runs take a minute.
    assert elapsed < 5.0, elapsed
