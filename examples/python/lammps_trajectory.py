"""A LAMMPS trajectory, every snapshot analysed in parallel: <Z> and the loop mix against time.

    python examples/python/lammps_trajectory.py [DUMP] [--threads N] [--png OUT.png]

Default DUMP: fixtures/trajectory/settle-300.dump (300 disks falling into a 4.2 mm box in
LAMMPS at μ = 0.5; fixtures/trajectory/in.trajectory says how it was made). Snapshots in which
the disks are still in flight have no contact network: they come back as InputError values
(errors="return") and are reported as such.
"""

import argparse
import json
import pathlib

import numpy as np

import hyperstat

ROOT = pathlib.Path(__file__).resolve().parents[2]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("dump", nargs="?", default=str(ROOT / "fixtures/trajectory/settle-300.dump"))
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--png", default="trajectory.png", help="figure (needs matplotlib)")
    a = ap.parse_args()

    frames = hyperstat.read_trajectory(a.dump)
    reports = hyperstat.analyze_many(frames, threads=a.threads, errors="return", allow_disconnected=True, theorems=False)
    rows = []
    print(f"{a.dump}: {len(frames)} snapshots")
    print(f"{'timestep':>9} {'grains':>6} {'<Z>':>6} {'loops':>6} {'odd':>5}")
    for p, r in zip(frames, reports):
        step = json.loads(p.meta_json)["timestep"]
        if isinstance(r, hyperstat.InputError):
            print(f"{step:>9} no network ({str(r).split(': ', 1)[1]})")
            continue
        d = r.to_dict()
        lp = r.loops
        rows.append((step, d["grains"], d["z_mean"], lp["length"].size, float(lp["odd"].mean())))
        print(f"{step:>9} {d['grains']:>6} {d['z_mean']:>6.3f} {lp['length'].size:>6} {rows[-1][4]:>5.2f}")
    if not rows:
        raise SystemExit("no snapshot has a contact network")
    t = np.array([r[0] for r in rows])
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("matplotlib is not installed: no figure")
        return
    fig, ax = plt.subplots(1, 2, figsize=(10, 4))
    ax[0].plot(t, [r[2] for r in rows], "o-")
    ax[0].set_xlabel("timestep")
    ax[0].set_ylabel("<Z> (active grains, walls in k)")
    ax[1].plot(t, [r[4] for r in rows], "o-")
    ax[1].set_xlabel("timestep")
    ax[1].set_ylabel("fraction of odd loops")
    fig.tight_layout()
    fig.savefig(a.png, dpi=120)
    print(f"figure: {a.png}")


if __name__ == "__main__":
    main()
