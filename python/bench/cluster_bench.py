"""The Dask benchmark of the guide's page "running on a cluster" (figures, not a timed test).

    python python/bench/cluster_bench.py [--grains 100000] [--frames 200] [--dir DIR] [--skip-many] [--workers 1,2]

Writes a LAMMPS trajectory of FRAMES snapshots of one deposition packing of GRAINS disks
(`hyperstat.generate`, seed 1; every snapshot the same disks, so every task has the same work),
then times, as whole calls:

1. `hyperstat.analyze_many([the packing's JSON] * 10, threads=1)`, FRAMES / 10 times: one
   machine, one core (in calls of 10: 200 reports of 10^5 grains held at once take 15 GB);
2. `hyperstat.dask.frames(DUMP, client, chunk=1)` (one task a frame) on a LocalCluster of 1 and
   of 2 worker processes (one thread each), after the workers have imported hyperstat.

Prints the times, the speed-up of 2 workers over 1, the overhead per task of 1 worker against
`analyze_many` ((T_dask,1 − T_many) / FRAMES), the load average before and after each run, and
checks that 1 and 2 workers give the same table.
"""

import argparse
import json
import os
import pathlib
import time

import hyperstat
import hyperstat.dask as hd


def write_dump(p: hyperstat.Packing, frames: int, path: pathlib.Path) -> None:
    x, y, r, ids = (a.tolist() for a in (p.x, p.y, p.r, p.ids))
    b = json.loads(p.to_json())["boundary"]
    box = b.get("box") or b
    xmin, xmax, ymin = box["xmin"], box["xmax"], box["ymin"]
    ymax = box.get("ymax") or 2.0 * max(a + b for a, b in zip(y, r))
    rows = "".join(f"{int(i)} 1 {a!r} {c!r} {d!r}\n" for i, a, c, d in zip(ids, x, y, r))
    with open(path, "w") as f:
        for k in range(frames):
            f.write(f"ITEM: TIMESTEP\n{1000 * k}\nITEM: NUMBER OF ATOMS\n{len(x)}\n")
            f.write(f"ITEM: BOX BOUNDS ff ff pp\n{xmin!r} {xmax!r}\n{ymin!r} {ymax!r}\n-0.5 0.5\n")
            f.write("ITEM: ATOMS id type x y radius\n")
            f.write(rows)


def timed(label: str, fn):
    load0 = os.getloadavg()
    t = time.perf_counter()
    out = fn()
    dt = time.perf_counter() - t
    load1 = os.getloadavg()
    print(f"{label}: {dt:.2f} s (load average {load0[0]:.2f} before, {load1[0]:.2f} after)", flush=True)
    return dt, out


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--grains", type=int, default=100_000)
    ap.add_argument("--frames", type=int, default=200)
    ap.add_argument("--dir", default="target/cluster-bench")
    ap.add_argument("--skip-many", action="store_true", help="leave out the analyze_many run")
    ap.add_argument("--workers", default="1,2", help="the worker counts to time (comma-separated)")
    a = ap.parse_args()
    from dask.distributed import Client, LocalCluster

    d = pathlib.Path(a.dir)
    d.mkdir(parents=True, exist_ok=True)
    dump, js = d / f"traj-{a.grains}-{a.frames}.dump", d / f"g{a.grains}.json"
    if not dump.exists() or not js.exists():
        p = hyperstat.generate(a.grains, seed=1)
        p.to_json(str(js))
        write_dump(hyperstat.read(js), a.frames, dump)
    print(f"{a.frames} frames of {a.grains} grains: {dump} ({dump.stat().st_size / 1e9:.2f} GB)", flush=True)
    results = {}
    if not a.skip_many:
        # In calls of 10 snapshots: the reports of 200 frames of 10^5 grains held at once take
        # about 15 GB (a report keeps its analysis); 20 calls add nothing measurable.
        def many():
            for k in range(0, a.frames, 10):
                hyperstat.analyze_many([js] * min(10, a.frames - k), threads=1)

        results["many"], _ = timed("analyze_many, 1 thread (calls of 10)", many)
    tables = {}
    for w in [int(w) for w in a.workers.split(",")]:
        with LocalCluster(n_workers=w, threads_per_worker=1, processes=True, dashboard_address=None) as cluster, Client(cluster) as client:
            client.run(lambda: __import__("hyperstat.dask"))
            results[w], tables[w] = timed(f"hyperstat.dask.frames, {w} worker process(es), one task a frame", lambda: hd.frames(dump, client, chunk=1))
    if 1 in tables and 2 in tables:
        assert tables[1].equals(tables[2]), "1 and 2 workers gave different tables"
        print(f"speed-up 2 workers / 1: {results[1] / results[2]:.3f}")
    if "many" in results and 1 in results:
        print(f"overhead per task, 1 worker against analyze_many: {(results[1] - results['many']) / a.frames * 1e3:.1f} ms "
              f"({(results[1] / results['many'] - 1) * 100:.1f} %)")


if __name__ == "__main__":
    main()
