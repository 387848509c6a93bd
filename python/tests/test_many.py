"""analyze_many: the same reports as a loop of analyze, in input order, on any thread count;
the GIL is released during long calls, and Ctrl-C interrupts them."""

import signal
import subprocess
import sys
import threading
import time

import pytest

import hyperstat
from test_report import strip_times


def inputs(root):
    files = [root / "fixtures" / n for n in ("dense-200.json", "hex.json", "triangle.json", "ring5.json", "dense-1681.json")]
    files.append(root / "fixtures/periodic/square-4x4.json")
    return files + [hyperstat.read(root / "fixtures/bowtie.json")]


def test_analyze_many_equals_a_loop_of_analyze(root):
    items = inputs(root)
    want = [strip_times((i if isinstance(i, hyperstat.Packing) else hyperstat.read(i)).analyze(mu=0.4).to_dict()) for i in items]
    for threads in (1, 2, 3):
        got = hyperstat.analyze_many(items, threads=threads, mu=0.4)
        assert [strip_times(r.to_dict()) for r in got] == want, threads


def test_analyze_many_errors_raise_or_return(root):
    items = [root / "fixtures/triangle.json", root / "fixtures/bad/nan.csv", root / "fixtures/bad/empty.json"]
    with pytest.raises(hyperstat.InputError) as e:
        hyperstat.analyze_many(items, threads=2)
    assert "nan.csv" in str(e.value)  # the first failure in input order
    got = hyperstat.analyze_many(items, threads=2, errors="return")
    assert isinstance(got[0], hyperstat.Report)
    assert isinstance(got[1], hyperstat.InputError) and "nan.csv" in str(got[1])
    assert isinstance(got[2], hyperstat.InputError) and "empty" in str(got[2])
    with pytest.raises(hyperstat.InputError):
        hyperstat.analyze_many(items, threads=0)
    with pytest.raises(hyperstat.InputError):
        hyperstat.analyze_many([42])
    assert hyperstat.analyze_many([]) == []


def test_the_gil_is_released_during_a_long_call(root):
    # A Python thread counts while the main thread is inside Rust; with the GIL held it
    # could not run at all until the call returned.
    count = [0]
    running = threading.Event()
    stop = threading.Event()

    def counter():
        running.set()
        while not stop.is_set():
            count[0] += 1

    t = threading.Thread(target=counter)
    t.start()
    running.wait()
    # Let the counter have the GIL, then measure only the span inside the Rust call.
    p = hyperstat.read(root / "fixtures/dense-1681.json")
    before = count[0]
    p.analyze(mu=0.5)
    during = count[0] - before
    stop.set()
    t.join()
    assert during > 1000, during


INTERRUPT = """
import os, signal, sys, threading, time, hyperstat
threading.Timer(1.0, lambda: os.kill(os.getpid(), signal.SIGINT)).start()
t = time.perf_counter()
try:
    {call}
    print("finished", time.perf_counter() - t)
except KeyboardInterrupt:
    print("interrupted", time.perf_counter() - t)
"""


@pytest.mark.parametrize(
    "call",
    [
        "hyperstat.analyze_many([{f!r}] * 400, threads=2, mu=0.5)",
        "hyperstat.settle(600, max_steps=10**9, max_time=1e5, every=2000)",
    ],
)
def test_ctrl_c_interrupts_a_long_call(root, call):
    code = INTERRUPT.format(call=call.format(f=str(root / "fixtures/dense-1681.json")))
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert p.returncode == 0, p.stderr
    word, secs = p.stdout.split()
    assert word == "interrupted", p.stdout
    assert float(secs) < 30.0
