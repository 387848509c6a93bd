"""The Python report equals the command line's, key for key and value for value."""

import json
import subprocess

import numpy as np
import pytest

import hyperstat

# Keys whose values are wall-clock times: the only ones allowed to differ between two runs.
TIME_KEYS = {"time_ms", "time_s", "times", "wall_time_s"}


def strip_times(v):
    if isinstance(v, dict):
        return {k: strip_times(x) for k, x in v.items() if k not in TIME_KEYS}
    if isinstance(v, list):
        return [strip_times(x) for x in v]
    return v


def keys(v, prefix=""):
    """Every key path of a JSON value."""
    out = set()
    if isinstance(v, dict):
        for k, x in v.items():
            out.add(prefix + k)
            out |= keys(x, prefix + k + ".")
    elif isinstance(v, list):
        for x in v:
            out |= keys(x, prefix + "[].")
    return out


def fixtures(root):
    files = sorted(root.glob("fixtures/*.json")) + sorted(root.glob("fixtures/*.dump"))
    files += sorted(root.glob("fixtures/boundaries/*.json"))
    files += sorted(root.glob("fixtures/periodic/*.json")) + sorted(root.glob("fixtures/moments/*.json"))
    return [f for f in files if not f.name.endswith("-local.dump")]


# Per fixture, the options it needs (as the CLI spells them, and as Python keywords).
OPTIONS = {
    "dense-1681.json": (["--mu", "0.5"], {"mu": 0.5}),
    "hex.json": (["--loops", "both"], {"loops": "both"}),
    "slope.json": (["--mu", "1.0", "--mu-roll", "0.1"], {"mu": 1.0, "mu_roll": 0.1}),
    "square-4x4.json": (["--pressure", "2.0"], {"pressure": 2.0}),
}


def cli_report(cli, path, args):
    p = subprocess.run([cli, "analyze", str(path), "--json", "-", "-q"] + args, capture_output=True, text=True)
    return p.returncode, p.stdout, p.stderr


def test_every_fixture_report_equals_cli(cli, root):
    checked = 0
    for f in fixtures(root):
        args, kw = OPTIONS.get(f.name, ([], {}))
        code, out, err = cli_report(cli, f, args)
        if code != 0:
            with pytest.raises(hyperstat.InputError) as e:
                hyperstat.read(f).analyze(**kw)
            assert err.strip() == f"hyperstat: error: {e.value}", f.name
            continue
        want = json.loads(out)
        got = hyperstat.read(f).analyze(**kw).to_dict()
        assert keys(got) == keys(want), f.name
        assert strip_times(got) == strip_times(want), f.name
        checked += 1
    assert checked >= 20


def test_lammps_local_and_fixed_types_equal_cli(cli, root):
    f, local = root / "fixtures/dense-1681.dump", root / "fixtures/dense-1681-local.dump"
    code, out, _ = cli_report(cli, f, ["--lammps-local", str(local)])
    assert code == 0
    got = hyperstat.read(f, lammps_local=local).analyze().to_dict()
    assert strip_times(got) == strip_times(json.loads(out))
    f = root / "fixtures/boundaries/pfp-rough-floor.dump"
    code, out, _ = cli_report(cli, f, ["--fixed-type", "2"])
    assert code == 0
    got = hyperstat.read(f, fixed_types=[2]).analyze().to_dict()
    assert strip_times(got) == strip_times(json.loads(out))


def test_bad_files_raise_the_cli_message(cli, root):
    rows = [l.split("\t") for l in (root / "fixtures/bad/expected.tsv").read_text().splitlines() if l and not l.startswith("#")]
    assert len(rows) >= 20
    for name, fragment in rows:
        path = root / "fixtures/bad" / name
        code, _, err = cli_report(cli, path, [])
        assert code == 2, name
        with pytest.raises(hyperstat.InputError) as e:
            hyperstat.read(path).analyze()
        assert isinstance(e.value, ValueError)
        assert fragment.strip() in str(e.value), name
        assert err.strip() == f"hyperstat: error: {e.value}", name


def test_embedded_scene_is_the_cli_default(cli):
    p = subprocess.run([cli, "analyze", "--json", "-", "-q"], capture_output=True, text=True)
    assert p.returncode == 0
    assert strip_times(hyperstat.embedded().analyze().to_dict()) == strip_times(json.loads(p.stdout))


def test_arrays_have_the_report_shapes_and_dtypes(root):
    rep = hyperstat.read(root / "fixtures/dense-1681.json").analyze(mu=0.5)
    d = rep.to_dict()
    c = rep.contacts
    k = d["contacts"]
    for name in ("i", "j", "i_index", "j_index"):
        assert c[name].dtype == np.int64 and c[name].shape == (k,)
    for name in ("gap", "f_n", "f_t", "moment"):
        assert c[name].dtype == np.float64 and c[name].shape == (k,)
    assert c["normal"].shape == (k, 2) and c["branch"].shape == (k, 2)
    assert len(c["body"]) == k
    assert (c["j"] == -1).sum() == d["wall_contacts"]
    assert np.allclose(np.hypot(c["normal"][:, 0], c["normal"][:, 1]), 1.0)
    # The normal of a grain pair points along the branch vector.
    pair = c["j"] >= 0
    br = c["branch"][pair]
    assert np.allclose(br / np.hypot(br[:, 0], br[:, 1])[:, None], c["normal"][pair])
    assert c["forces_source"] == "cone"
    assert np.all(c["f_n"] >= -1e-9) and np.all(np.abs(c["f_t"]) <= 0.5 * c["f_n"] + 1e-9)
    lp = rep.loops
    lam = d["loops"]["count"]
    assert lp["length"].shape == (lam,) and lp["offsets"].shape == (lam + 1,)
    assert lp["offsets"][-1] == lp["contacts"].size == lp["vertices"].size
    assert np.array_equal(np.diff(lp["offsets"]), lp["length"])
    assert int(lp["odd"].sum()) == d["loops"]["odd"]
    assert int(lp["through_wall"].sum()) == d["loops"]["through_wall"]
    assert np.array_equal(np.bincount(lp["length"])[3:], np.array([d["loops"]["histogram"].get(str(n), 0) for n in range(3, lp["length"].max() + 1)]))
    s = rep.loop_sums
    assert s["alpha"].shape == (lam,)
    assert np.isnan(s["beta"][lp["odd"]]).all() and not np.isnan(s["beta"][~lp["odd"]]).any()
    # α of each loop is Σ f_t over its contacts.
    o, ft = lp["offsets"], c["f_t"]
    alpha = np.array([ft[lp["contacts"][o[n]:o[n + 1]]].sum() for n in range(lam)])
    assert np.allclose(alpha, s["alpha"], rtol=0, atol=1e-15)
    assert rep.rattler_ids.dtype == np.int64 and rep.rattler_ids.size == d["rattlers"]
    assert rep.grain_ids.size == d["grains"]


def test_loop_sums_of_file_forces_match_the_report(root):
    rep = hyperstat.read(root / "fixtures/periodic/torus-500.json").analyze()
    d = rep.to_dict()
    s = rep.loop_sums
    assert s is not None and s["forces_source"] == "file"
    odd = rep.loops["odd"]
    if odd.any():
        assert np.isclose(s["alpha"][odd].mean(), d["loop_sums"]["from_ft"]["alpha_odd"])
    if (~odd).any():
        assert np.isclose(s["beta"][~odd].mean(), d["loop_sums"]["from_ft"]["beta_even"])
    assert hyperstat.read(root / "fixtures/triangle.json").analyze().loop_sums is None


def test_local_mcb_has_hortons_lengths(root):
    p = hyperstat.read(root / "fixtures/dense-1681.json")
    a = p.analyze(loops="mcb", mcb_method="local", theorems=False).to_dict()["mcb"]
    b = p.analyze(loops="mcb", mcb_method="horton", theorems=False).to_dict()["mcb"]
    assert a["complete"] and a["method"] == "local"
    assert a["stats"]["histogram"] == b["stats"]["histogram"]
    assert "local" in a["time_ms"]


def test_cone_time_limit_reaches_clarabel(root):
    p = hyperstat.read(root / "fixtures/dense-200.json")
    c = p.analyze(mu=1.0, theorems=False, cone_time_limit=1e-6).to_dict()["forces"]["cone"]
    assert c["status"] == "MaxTime"


def test_threads_give_the_same_report(root):
    p = hyperstat.read(root / "fixtures/dense-1681.json")
    one = strip_times(json.loads(p.analyze().to_json()))
    two = strip_times(json.loads(p.analyze(threads=2).to_json()))
    assert one["theorems"]["safe_drops"] and one == two
    for bad in (0, 999):
        with pytest.raises(hyperstat.InputError, match="threads"):
            p.analyze(threads=bad)


def test_local_mcb_on_the_torus_has_hortons_lengths(root):
    p = hyperstat.read(root / "fixtures/periodic/torus-500.json")
    a = p.analyze(loops="mcb", mcb_method="local", theorems=False).to_dict()["mcb"]
    b = p.analyze(loops="mcb", mcb_method="horton", theorems=False).to_dict()["mcb"]
    assert a["complete"] and a["stats"]["histogram"] == b["stats"]["histogram"]
    tiny = hyperstat.read(root / "fixtures/periodic/square-3x3.json")
    with pytest.raises(hyperstat.InputError, match="local method"):
        tiny.analyze(loops="mcb", mcb_method="local", theorems=False)
