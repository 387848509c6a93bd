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
    # A Python thread stamps the time while the main thread is inside Rust (the cone check of
    # the 1681-grain scene, about 0.25 s). With the GIL held it could not run at all inside the
    # call (it would catch up only after the call returns), so stamps strictly inside the call's
    # span prove the GIL was released.
    stamps = []
    running = threading.Event()
    stop = threading.Event()

    def counter():
        running.set()
        n = 0
        while not stop.is_set():
            n += 1
            if n % 200 == 0:
                stamps.append(time.perf_counter())

    p = hyperstat.read(root / "fixtures/dense-1681.json")
    t = threading.Thread(target=counter)
    t.start()
    running.wait()
    t0 = time.perf_counter()
    p.analyze(mu=0.5)
    t1 = time.perf_counter()
    stop.set()
    t.join()
    margin = 0.2 * (t1 - t0)
    inside = [s for s in stamps if t0 + margin < s < t1 - margin]
    assert t1 - t0 > 0.05
    assert len(inside) > 10, (len(inside), t1 - t0)


# SIGINT's handler is set explicitly: a process started in the background by a shell without job
# control inherits SIGINT ignored, and Python then installs no KeyboardInterrupt handler.
INTERRUPT = """
import os, signal, sys, threading, time, hyperstat
signal.signal(signal.SIGINT, signal.default_int_handler)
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
