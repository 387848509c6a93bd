"""Benchmarks of the Python package (a report of figures, not a timed test).

    python python/bench/bench.py [--repeats N] [--out FILE.json]

1. Overhead: `Packing.analyze` from Python against the same library call in a plain Rust
   process (`cargo run --release --example analyze_time`) on the 1681-grain scene, for three
   settings (theorems only; no theorems; the cone check at μ = 0.5). Medians of N calls each, in
   alternation, after one warm-up call.
2. `analyze_many` on 1 and 2 threads over 100 snapshots: the 26 frames of the committed LAMMPS
   trajectory (fixtures/trajectory/settle-300.dump) cycled to 100, and 100 copies of the
   1681-grain scene; medians of N runs.
"""

import argparse
import json
import pathlib
import statistics
import subprocess
import time

import hyperstat

ROOT = pathlib.Path(__file__).resolve().parents[2]
SCENE = ROOT / "fixtures/dense-1681.json"
SETTINGS = [("theorems", {}), ("no theorems", {"theorems": False}), ("cone at mu 0.5", {"mu": 0.5})]


def rust_median(repeats, kw):
    args = ["cargo", "run", "--release", "--quiet", "--example", "analyze_time", "--", str(SCENE), str(repeats)]
    args += [str(kw.get("mu", "-")), "theorems" if kw.get("theorems", True) else "no-theorems"]
    out = subprocess.run(args, cwd=ROOT, capture_output=True, text=True, check=True).stdout
    return json.loads(out)


def python_median(repeats, kw):
    p = hyperstat.read(SCENE)
    p.analyze(**kw)
    wall, inside = [], []
    for _ in range(repeats):
        t = time.perf_counter()
        r = p.analyze(**kw)
        wall.append(time.perf_counter() - t)
        inside.append(r.rust_seconds)
    return statistics.median(wall), statistics.median(inside), r.z_mean


def many(items, threads, repeats, kw):
    hyperstat.analyze_many(items[:4], threads=threads, errors="return", **kw)
    ts = []
    for _ in range(repeats):
        t = time.perf_counter()
        hyperstat.analyze_many(items, threads=threads, errors="return", **kw)
        ts.append(time.perf_counter() - t)
    return statistics.median(ts)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeats", type=int, default=9)
    ap.add_argument("--out", default=None)
    a = ap.parse_args()
    out = {"overhead": [], "analyze_many": []}
    print("1. analyze on the 1681-grain scene: Python call against the Rust call (medians)")
    for name, kw in SETTINGS:
        rust = rust_median(a.repeats, kw)
        wall, inside, z = python_median(a.repeats, kw)
        assert abs(z - rust["z_mean"]) == 0.0
        ratio = wall / rust["median_s"]
        out["overhead"].append({"setting": name, "rust_s": rust["median_s"], "python_s": wall, "python_inside_s": inside, "ratio": ratio})
        print(f"   {name:16} Rust {rust['median_s'] * 1e3:8.2f} ms   Python {wall * 1e3:8.2f} ms (library part {inside * 1e3:8.2f} ms)   ratio {ratio:.3f}")
    frames = hyperstat.read_trajectory(ROOT / "fixtures/trajectory/settle-300.dump")
    traj = [frames[k % len(frames)] for k in range(100)]
    dense = [hyperstat.read(SCENE)] * 100
    print("2. analyze_many over 100 snapshots, 1 and 2 threads (medians)")
    for name, items, kw in [
        ("trajectory (300 disks), theorems", traj, {"allow_disconnected": True}),
        ("trajectory (300 disks), cone at mu 0.5", traj, {"allow_disconnected": True, "mu": 0.5}),
        ("1681-grain scene, theorems", dense, {}),
    ]:
        t1 = many(items, 1, a.repeats, kw)
        t2 = many(items, 2, a.repeats, kw)
        out["analyze_many"].append({"snapshots": name, "one_thread_s": t1, "two_threads_s": t2, "speedup": t1 / t2})
        print(f"   {name:40} 1 thread {t1:7.3f} s   2 threads {t2:7.3f} s   speedup {t1 / t2:.2f}")
    if a.out:
        pathlib.Path(a.out).write_text(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
