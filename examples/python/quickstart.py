"""Quick start: read a packing, analyse it, look at its loops.

    python examples/python/quickstart.py [PACKING] [--mu M] [--png OUT.png]

Without PACKING: the embedded 1681-grain scene. With matplotlib installed, draws the packing
with its loops coloured by parity (odd loops orange, even loops blue) into OUT.png.
"""

import argparse
import collections

import numpy as np

import hyperstat


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("packing", nargs="?", help="packing file (JSON, LAMMPS dump, x y r text)")
    ap.add_argument("--mu", type=float, default=0.5, help="friction coefficient of the cone check")
    ap.add_argument("--png", default="quickstart.png", help="figure (needs matplotlib)")
    a = ap.parse_args()

    p = hyperstat.read(a.packing) if a.packing else hyperstat.embedded()
    rep = p.analyze(mu=a.mu)
    d = rep.to_dict()
    e = d["euler"]
    print(f"{p.source}: g = {d['grains']} grains, k = {d['contacts']} contacts, <Z> = {d['z_mean']:.4f}")
    print(f"Euler: k = g + λ − ε: {e['k']} = {e['g']} + {e['lambda']} − {e['epsilon']} ({'holds' if e['holds'] else 'FAILS'})")
    loops = rep.loops
    hist = collections.Counter(loops["length"].tolist())
    print("loops by length:", ", ".join(f"{n}: {hist[n]}" for n in sorted(hist)))
    th = d["theorems"]
    print(f"augmented torque system nonsingular: {th['nonsingular']}")
    cone = d["forces"]["cone"]
    print(f"friction cone at μ = {a.mu}: {cone['feasible']} (max mobilization {cone['max_mobilization']})")
    c = rep.contacts
    if c["forces_source"] != "none":
        fn = c["f_n"]
        print(f"normal forces: mean {fn.mean():.3e} N, max {fn.max():.3e} N ({c['forces_source']})")
        s = rep.loop_sums
        odd = loops["odd"]
        print(f"mean α on odd loops {np.mean(s['alpha'][odd]):.3e} N, mean |β| on even loops {np.mean(np.abs(s['beta'][~odd])):.3e} N")

    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        from matplotlib.collections import PatchCollection, PolyCollection
        from matplotlib.patches import Circle
    except ImportError:
        print("matplotlib is not installed: no figure")
        return
    x, y, r = p.x, p.y, p.r
    index = {gid: k for k, gid in enumerate(p.ids.tolist())}
    active = np.array([index[g] for g in rep.grain_ids.tolist()])
    polys, colours = [], []
    o, v = loops["offsets"], loops["vertices"]
    g = d["grains"]
    for n in range(len(loops["length"])):
        walk = v[o[n]:o[n + 1]]
        if loops["through_wall"][n]:
            continue  # a loop through the wall vertex has no polygon of grain centres
        pts = [(x[active[w]], y[active[w]]) for w in walk if w < g]
        polys.append(pts)
        colours.append("#f4a261" if loops["odd"][n] else "#8ecae6")
    fig, ax = plt.subplots(figsize=(7, 7))
    ax.add_collection(PolyCollection(polys, facecolors=colours, edgecolors="none", alpha=0.8))
    ax.add_collection(PatchCollection([Circle((x[k], y[k]), r[k]) for k in range(len(p))], facecolor="none", edgecolor="#333", linewidth=0.3))
    ax.set_xlim(x.min() - r.max(), x.max() + r.max())
    ax.set_ylim(y.min() - r.max(), y.max() + r.max())
    ax.set_aspect("equal")
    ax.set_title(f"{d['grains']} grains, <Z> = {d['z_mean']:.3f}: odd loops orange, even blue")
    fig.savefig(a.png, dpi=120)
    print(f"figure: {a.png}")


if __name__ == "__main__":
    main()
