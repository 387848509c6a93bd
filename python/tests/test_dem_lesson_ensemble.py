"""The ring lesson, the DEM and the ensemble from Python give the command line's results."""

import csv
import json
import subprocess

import numpy as np
import pytest

import hyperstat


@pytest.mark.parametrize("G", [2, 3, 4, 5, 9, 64, 65])
def test_loop_equals_cli_loop_json(cli, G):
    p = subprocess.run([cli, "loop", str(G), "--json", "-"], capture_output=True, text=True, check=True)
    want = json.loads(p.stdout)
    got = hyperstat.loop(G)
    text = got.pop("text")
    assert got == want
    assert text == subprocess.run([cli, "loop", str(G)], capture_output=True, text=True, check=True).stdout
    assert got["det"] == ("0" if G % 2 == 0 else "2")


def test_loop_refuses_bad_sizes():
    for G in (1, 0, -3, 100_001):
        with pytest.raises(hyperstat.InputError):
            hyperstat.loop(G)


def test_settle_max_steps_alone_is_the_step_limit():
    """As the command line's: a step count given alone is the limit (not raised to 0.2 s of
    physical time); with max_time, the larger of both."""
    alone = json.loads(hyperstat.settle(40, max_steps=300).meta_json)
    assert (alone["steps"], alone["step_limit"]) == (300, 300)
    both = json.loads(hyperstat.settle(40, max_steps=300, max_time=1e-3).meta_json)
    assert both["step_limit"] == 356


def test_settle_equals_cli_settle_bit_for_bit(cli, tmp_path):
    out = tmp_path / "settled.json"
    subprocess.run([cli, "settle", "--n", "60", "--max-steps", "30000", "--max-time", "0", "--out", str(out)], check=True, capture_output=True)
    want = hyperstat.read(out)
    seen = []
    got = hyperstat.settle(60, max_steps=30000, max_time=0.0, progress=seen.append, every=5000)
    assert np.array_equal(got.x, want.x) and np.array_equal(got.y, want.y) and np.array_equal(got.r, want.r)
    assert [s["step"] for s in seen] == list(range(5000, 30001, 5000))[: len(seen)] and len(seen) >= 1
    assert all(set(s) == {"step", "e_star", "elapsed_s", "particle_steps_per_s"} for s in seen)
    two = hyperstat.settle(60, max_steps=30000, max_time=0.0, threads=2)
    assert np.array_equal(two.x, got.x) and np.array_equal(two.y, got.y)
    meta = json.loads(got.meta_json)
    assert meta["steps"] == json.loads(want.meta_json)["steps"]
    # order="space" equals `settle FILE --order space` bit for bit.
    out2 = tmp_path / "space.json"
    subprocess.run([cli, "settle", str(out), "--order", "space", "--max-steps", "5000", "--max-time", "0", "--out", str(out2)], check=True, capture_output=True)
    want2 = hyperstat.read(out2)
    got2 = hyperstat.settle(packing=want, order="space", max_steps=5000, max_time=0.0)
    assert np.array_equal(got2.x, want2.x) and np.array_equal(got2.y, want2.y)
    assert not np.array_equal(got2.x, hyperstat.settle(packing=want, max_steps=5000, max_time=0.0).x)
    with pytest.raises(hyperstat.InputError):
        hyperstat.settle(packing=want, order="random")
    with pytest.raises(hyperstat.InputError):
        hyperstat.settle(60, test=16)
    with pytest.raises(hyperstat.InputError):
        hyperstat.settle(0)
    with pytest.raises(hyperstat.InputError):
        hyperstat.settle(packing=hyperstat.read(__import__("pathlib").Path(__file__).parents[2] / "fixtures/periodic/square-4x4.json"))


def test_sweep_equals_cli_sweep(cli, tmp_path):
    a, b = tmp_path / "cli", tmp_path / "py"
    args = ["--n", "60", "--stages", "2", "--max-steps", "20000", "--max-time", "0"]
    subprocess.run([cli, "sweep", "--out", str(a)] + args, check=True, capture_output=True)
    lines = []
    recs = hyperstat.sweep(b, n=60, stages=2, max_steps=20000, max_time=0.0, progress=lines.append)
    with open(a / "summary.csv") as f:
        want = list(csv.DictReader(f))
    assert len(recs) == len(want) == 2
    for r, w in zip(recs, want):
        assert r["steps"] == int(w["steps"]) and r["z_mean"] == float(w["z_mean"]) and r["file"] == w["file"]
        pa, pb = hyperstat.read(a / w["file"]), hyperstat.read(b / r["file"])
        assert np.array_equal(pa.x, pb.x) and np.array_equal(pa.y, pb.y)
    assert any("stage 1" in l for l in lines)


@pytest.mark.parametrize("walk", ["local", "chrr", "billiard"])
def test_ensemble_equals_cli_ensemble(cli, root, tmp_path, walk):
    f = root / "fixtures/periodic/torus-500.json"
    common = ["--mu", "0.1", "--samples", "30", "--chains", "2", "--burn", "5", "--seed", "3", "--walk", walk]
    subprocess.run([cli, "ensemble", str(f), "--out", str(tmp_path / "cli")] + common, check=True, capture_output=True)
    want = json.loads((tmp_path / "cli" / "summary.json").read_text())
    got = hyperstat.ensemble(f, 0.1, samples=30, chains=2, burn=5, seed=3, out=tmp_path / "py", walk=walk)
    s = got["summary"]
    assert s["walk"] == walk
    strip = lambda d: {k: v for k, v in d.items() if not k.startswith("time")}
    assert strip(s) == strip(want)
    k = s["contacts"]
    assert got["forces"].shape == (2, 30, 2 * k)
    assert got["observables"].shape == (2, 30, len(got["observable_names"]))
    assert len(got["contacts"]) == k
    # The samples are the CLI's forces.csv rows.
    with open(tmp_path / "cli" / "forces.csv") as fh:
        rows = list(csv.reader(fh))
    first = np.array([float(v) for v in rows[1][2:]])
    assert np.allclose(first, got["forces"][0, 0], rtol=1e-15, atol=0)
    assert (tmp_path / "py" / "summary.json").exists()


def test_progress_true_prints_lines_without_tqdm(capsys):
    try:
        import tqdm  # noqa: F401
    except ImportError:
        hyperstat.settle(60, max_steps=10000, max_time=0.0, every=5000, progress=True)
        err = capsys.readouterr().err
        lines = err.strip().splitlines()
        assert [l.split(",")[0] for l in lines] == ["step 5000", "step 10000"], err
        assert all("e_star" in l for l in lines)
    else:
        hyperstat.settle(60, max_steps=10000, max_time=0.0, every=5000, progress=True)
        assert "it" in capsys.readouterr().err


def test_ensemble_with_moments_has_a_moment_per_contact(root):
    f = root / "fixtures/periodic/torus-500.json"
    got = hyperstat.ensemble(f, 0.1, mu_roll=0.05, samples=5, chains=2, burn=2, seed=3)
    s = got["summary"]
    k, g = s["contacts"], s["grains"]
    assert s["params"]["mu_roll"] == 0.05
    assert s["dimension"] == 3 * k - 3 * g + 1
    assert got["forces"].shape == (2, 5, 3 * k)
    m = got["forces"][..., 2 * k:]
    assert np.abs(m).max() > 0.0
    with pytest.raises(hyperstat.InputError, match="mu-roll"):
        hyperstat.ensemble(f, 0.1, mu_roll=-1.0, samples=5, chains=2)


def test_ensemble_names_a_bad_walk_or_its_parameters(root):
    f = root / "fixtures/dense-200.json"
    with pytest.raises(hyperstat.InputError, match="walk"):
        hyperstat.ensemble(f, 1.0, samples=4, walk="gibbs")
    with pytest.raises(hyperstat.InputError, match="patch-radius"):
        hyperstat.ensemble(f, 1.0, samples=4, patch_radius=9)
    with pytest.raises(hyperstat.InputError, match="billiard-length"):
        hyperstat.ensemble(f, 1.0, samples=4, walk="billiard", billiard_length=0.0)
    with pytest.raises(hyperstat.InputError, match="billiard-cache-mb"):
        hyperstat.ensemble(f, 1.0, samples=4, walk="billiard", billiard_cache_mb=float("nan"))
