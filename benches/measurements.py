#!/usr/bin/env python3
"""Regenerate docs/guide/src/measurements.md: the speed figures of issue #35, each with its command, the
date and the machine, whole processes, medians, the peer run in the same script where there is
one (its runs interleaved with ours, A B A B ..., so that a drift of the machine's speed hits
both alike).

    python3 benches/measurements.py [--build] [--runs N] [--out docs/guide/src/measurements.md]

Needs a release build (`cargo build --release`; the script runs it) and python3; the MCB peer
in ../shared/peers/mcb/ needs numpy (a virtual environment target/peervenv is made for it when
this python has none). `--build` also times a first build: a fresh clone of
this checkout built with `cargo build --release` into an empty target folder (crates already
downloaded), then `cargo test --release --no-run` after it (what the test command adds).
Times are wall-clock medians of whole processes; the machine is named by /proc/cpuinfo and its
load average at the start is printed beside the figures (a busy machine shows in it).
"""
import argparse
import datetime
import json
import os
import pathlib
import platform
import re
import shutil
import statistics
import subprocess
import sys
import tempfile
import time

ROOT = pathlib.Path(__file__).resolve().parent.parent
PEER = ROOT.parent / "shared" / "peers" / "mcb"
BIN = ROOT / "target" / "release" / "hyperstat"


def run(cmd, **kw):
    t = time.perf_counter()
    out = subprocess.run(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, **kw)
    dt = time.perf_counter() - t
    if out.returncode != 0:
        sys.exit(f"{' '.join(map(str, cmd))}: exit {out.returncode}: {out.stderr.decode()[-500:]}")
    return dt


def median_of(cmds, runs, warmup=1):
    """Each command's median wall time, the commands run in turn (A B A B ...)."""
    for _ in range(warmup):
        for c in cmds:
            run(c)
    times = [[] for _ in cmds]
    for _ in range(runs):
        for i, c in enumerate(cmds):
            times[i].append(run(c))
    return [statistics.median(t) for t in times], times


def machine():
    model = "unknown CPU"
    try:
        for line in open("/proc/cpuinfo"):
            if line.startswith("model name"):
                model = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return f"{model}, {os.cpu_count()} cores, {platform.system()} {platform.release()}"


def peer_text(json_path, txt_path):
    """The packing as the peer's text layout (and hyperstat's): `# box`, `# tol`, `x y r`; the
    lid 10 radii above the top grain, so that neither side sees a lid contact."""
    d = json.load(open(json_path))
    b = d["boundary"]
    g = d["grains"]
    rbar = sum(q["r"] for q in g) / len(g)
    top = max(q["y"] + q["r"] for q in g) + 10 * rbar
    tol = 1e-6 * rbar
    with open(txt_path, "w") as f:
        f.write(f"# box {b['xmin']!r} {b['xmax']!r} {b['ymin']!r} {top!r}\n# tol {tol!r}\n")
        for q in g:
            f.write(f"{q['x']!r} {q['y']!r} {q['r']!r}\n")


PEER_SNIPPET = """
import sys, time
sys.path.insert(0, {peer!r})
from packing_common import Packing
from horton import horton_mcb
P = Packing({path!r}); F = P.faces()
L = sorted(len(f) for f in F)
B = horton_mcb(P, lmax=L[-2])
print(len(B))
"""


def peer_python():
    """A python with numpy for the peer: this one, else a virtual environment made for it."""
    if subprocess.run([sys.executable, "-c", "import numpy"], capture_output=True).returncode == 0:
        return sys.executable
    venv = ROOT / "target" / "peervenv"
    py = venv / "bin" / "python"
    if not py.exists():
        subprocess.run([sys.executable, "-m", "venv", venv], check=True)
        subprocess.run([py, "-m", "pip", "install", "--quiet", "numpy"], check=True)
    return str(py)


def mcb_figures(work, runs):
    rows = []
    for n in (5000, 20000):
        js, txt = work / f"g{n}.json", work / f"g{n}.txt"
        subprocess.run([BIN, "generate", "--grains", str(n), "--out", js], check=True,
                       capture_output=True)
        peer_text(js, txt)
        ours = [BIN, "analyze", txt, "--no-theorems", "--loops", "mcb", "--contact-rule", "gap",
                "--gap-tol", "1e-6"]
        # The same graph and basis size on both sides.
        r = json.loads(subprocess.run(ours + ["--json", "-", "--quiet"], check=True,
                                      capture_output=True).stdout)
        peer = [peer_python(), "-c", PEER_SNIPPET.format(peer=str(PEER), path=str(txt))]
        pb = int(subprocess.run(peer, check=True, capture_output=True).stdout)
        if pb != r["mcb"]["dimension"]:
            sys.exit(f"g{n}: the peer's basis has {pb} cycles, ours {r['mcb']['dimension']}")
        (ta, tb), _ = median_of([ours, peer], runs if n == 5000 else max(3, runs // 2))
        rows.append((n, r["mcb"]["method"], r["mcb"]["dimension"], ta, tb, " ".join(map(str, ours[1:]))))
    return rows


def cone_figure():
    """The project's own benchmark (benches/forces.rs, divan): its median."""
    out = subprocess.run(["cargo", "bench", "--bench", "forces", "--", "clarabel_cone_check_1681"],
                         cwd=ROOT, capture_output=True, text=True, check=True).stdout
    line = next(l for l in out.splitlines() if "clarabel_cone_check_1681" in l)
    # divan: "name  fastest │ slowest │ median │ mean │ samples │ iters" (name and fastest in one cell)
    cells = [c.strip() for c in re.split(r"[│|]", line)]
    med = cells[2]
    m = re.match(r"([\d.]+)\s*(ns|µs|us|ms|s)", med)
    scale = {"ns": 1e-9, "µs": 1e-6, "us": 1e-6, "ms": 1e-3, "s": 1.0}[m.group(2)]
    return float(m.group(1)) * scale


def build_figures():
    tmp = pathlib.Path(tempfile.mkdtemp(prefix="hs-build-"))
    try:
        subprocess.run(["git", "clone", "-q", str(ROOT), tmp / "hs"], check=True)
        env = dict(os.environ, CARGO_TARGET_DIR=str(tmp / "target"))
        t_build = run(["cargo", "build", "--release"], cwd=tmp / "hs", env=env)
        t_test = run(["cargo", "test", "--release", "--no-run"], cwd=tmp / "hs", env=env)
        return t_build, t_test
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--build", action="store_true", help="also time a first build on a fresh clone")
    ap.add_argument("--runs", type=int, default=10)
    ap.add_argument("--out", default=str(ROOT / "docs" / "guide" / "src" / "measurements.md"))
    a = ap.parse_args()
    load = os.getloadavg()
    subprocess.run(["cargo", "build", "--release"], cwd=ROOT, check=True, capture_output=True)
    commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=ROOT, capture_output=True,
                            text=True).stdout.strip()
    work = pathlib.Path(tempfile.mkdtemp(prefix="hs-meas-"))
    print("analyze ...", file=sys.stderr)
    (t_full, t_not), _ = median_of([[BIN, "analyze"], [BIN, "analyze", "--no-theorems"]], a.runs * 2)
    print("minimum cycle basis against the peer ...", file=sys.stderr)
    mcb = mcb_figures(work, a.runs)
    print("cone benchmark ...", file=sys.stderr)
    cone = cone_figure()
    build = None
    if a.build:
        print("first build on a fresh clone ...", file=sys.stderr)
        build = build_figures()
    shutil.rmtree(work, ignore_errors=True)
    ms = lambda s: f"{s * 1e3:.1f} ms"
    today = datetime.date.today().isoformat()
    L = [
        "# Measurements",
        "",
        f"Made by `python3 benches/measurements.py{' --build' if a.build else ''} --runs {a.runs}` on {today}, commit {commit};",
        f"{machine()}; load average {load[0]:.2f} at the start. Whole processes, wall-clock medians;",
        "the peer's runs interleaved with ours. The old figure is the one issue #35 quotes (2026-12-23).",
        "",
        "| figure | now | target | old | command |",
        "|---|---|---|---|---|",
        f"| analyze, embedded 1681-grain scene, theorems included | {ms(t_full)} | ≤ 15 ms | 41 ms | `hyperstat analyze` |",
        f"| analyze, the same without the theorems | {ms(t_not)} | | 15 ms | `hyperstat analyze --no-theorems` |",
    ]
    for n, method, dim, ta, tb, cmd in mcb:
        L.append(f"| minimum cycle basis, {n} grains ({dim} cycles, method {method}) against the Python Horton peer | {ms(ta)} against {tb:.2f} s: **{tb / ta:.1f}×** | ≥ 30× | {'17×' if n == 5000 else '19×'} | `hyperstat {cmd}`; peer: `../shared/peers/mcb/horton.py` on the same file |")
    L.append(f"| rigid cone check, 1681 grains, μ = 0.5 (with the re-check) | {ms(cone)} | ≤ 100 ms | 176 ms | `cargo bench --bench forces -- clarabel_cone_check_1681` (median) |")
    if build:
        L.append(f"| first build on a fresh clone (crates downloaded) | {build[0]:.0f} s | < 120 s | 264 s | `cargo build --release` |")
        L.append(f"| then the Rust tests' build | {build[1]:.0f} s | | | `cargo test --release --no-run` |")
    L += ["", "Regenerate with the command above; `--build` adds the build times (a few minutes).", ""]
    pathlib.Path(a.out).write_text("\n".join(L))
    print("\n".join(L))


main()
