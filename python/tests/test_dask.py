"""hyperstat.dask on a real dask.distributed LocalCluster of worker processes: the same table as
the command line's series and as the one-machine run, bit for bit, in input order; failures as
values; a worker killed in the middle of a run loses no result; ensembles one task per chain and
sweeps one task per preset give the local run's bits."""

import json
import os
import signal
import subprocess
import sys
import threading
import time

import pytest

pd = pytest.importorskip("pandas")
distributed = pytest.importorskip("dask.distributed")

import hyperstat
import hyperstat.dask as hd
from test_report import strip_times

DUMP = "fixtures/trajectory/settle-300.dump"


@pytest.fixture(scope="module")
def client():
    # Worker processes, not threads: each task's inputs and results cross a process boundary.
    cluster = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None)
    c = distributed.Client(cluster)
    yield c
    c.close()
    cluster.close()


def cli_series(cli, root, tmp_path, spec, *opts):
    out = tmp_path / f"cli-{spec.replace(':', '_')}.csv"
    jsonl = tmp_path / "cli.jsonl"
    subprocess.run(
        [cli, "analyze", str(root / DUMP), "--frames", spec, "--series", str(out), "--json", str(jsonl), "--quiet", *opts],
        check=True,
        capture_output=True,
    )
    return out, jsonl


def test_frames_equal_the_command_lines_series_bit_for_bit(client, cli, root, tmp_path):
    want, jsonl = cli_series(cli, root, tmp_path, "2:26:3")
    local = hd.frames(root / DUMP, None, frames="2:26:3", errors="return")
    mine = tmp_path / "dask.csv"
    got, reports = hd.frames(root / DUMP, client, frames="2:26:3", errors="return", chunk=2, full=True, series=mine)
    # The CSV bytes are the command line's; the table is that CSV read back, on any worker count.
    assert mine.read_bytes() == want.read_bytes()
    pd.testing.assert_frame_equal(got, pd.read_csv(want), check_exact=True)
    pd.testing.assert_frame_equal(got, local, check_exact=True)
    assert list(got["frame"]) == list(range(2, 26, 3))
    # The full reports are the command line's JSON lines (one a frame with a network).
    lines = [json.loads(l) for l in jsonl.read_text().splitlines()]
    ok = [r for r in reports if isinstance(r, dict)]
    assert [strip_times(r) for r in ok] == [strip_times(r) for r in lines]
    assert len(ok) == int((got["status"] == "ok").sum())


def test_failures_follow_the_errors_rule(client, root):
    # The first frames of the settling run have grains in flight: no contact network.
    table = hd.frames(root / DUMP, client, frames="0:4", errors="return", chunk=1)
    assert (table["status"] != "ok").any(), table["status"]
    first_bad = table.loc[table["status"] != "ok", "status"].iloc[0]
    with pytest.raises(hyperstat.InputError) as e:
        hd.frames(root / DUMP, client, frames="0:4", chunk=1)
    assert str(e.value) == first_bad
    items = [root / "fixtures/triangle.json", root / "fixtures/bad/nan.csv", root / "fixtures/bad/empty.json"]
    with pytest.raises(hyperstat.InputError) as e:
        hd.analyze_many(items, client)
    assert "nan.csv" in str(e.value)  # the first failure in input order
    table, reports = hd.analyze_many(items, client, errors="return", full=True, chunk=1)
    assert list(table["status"] == "ok") == [True, False, False]
    assert isinstance(reports[0], dict)
    assert isinstance(reports[1], hyperstat.InputError) and "nan.csv" in str(reports[1])
    assert isinstance(reports[2], hyperstat.InputError) and "empty" in str(reports[2])
    with pytest.raises(hyperstat.InputError):
        hd.frames(root / DUMP, client, errors="ignore")
    with pytest.raises(TypeError):
        hd.frames(root / DUMP, client, no_such_option=1)


def test_analyze_many_pickles_packings_and_equals_analyze_many(client, root):
    files = [root / "fixtures" / n for n in ("dense-200.json", "hex.json", "ring5.json")]
    items = files + [hyperstat.read(root / "fixtures/bowtie.json"), hyperstat.read(root / "fixtures/periodic/square-4x4.json")]
    want = [strip_times(r.to_dict()) for r in hyperstat.analyze_many(items, mu=0.4)]
    table, reports = hd.analyze_many(items, client, full=True, chunk=2, mu=0.4)
    assert [strip_times(r) for r in reports] == want
    assert list(table["frame"]) == list(range(len(items)))
    local = hd.analyze_many(items, None, mu=0.4)
    pd.testing.assert_frame_equal(table, local, check_exact=True)


def test_progress_is_called_once_a_task(client, root):
    seen = []
    hd.frames(root / DUMP, client, frames="20:26", chunk=2, progress=lambda done, n: seen.append((done, n)))
    assert seen == [(1, 3), (2, 3), (3, 3)]


def test_a_worker_killed_mid_run_loses_no_result(client, cli, root, tmp_path):
    want, _ = cli_series(cli, root, tmp_path, "10:26", "--mu", "0.5")
    resume = tmp_path / "resume"
    pids = client.run(os.getpid)  # worker address -> its process id
    done = []
    result = {}

    def run():
        result["table"] = hd.frames(
            root / DUMP, client, frames="10:26", chunk=1, errors="return", mu=0.5, resume=resume,
            progress=lambda k, n: done.append(k),
        )

    t = threading.Thread(target=run)
    t.start()
    deadline = time.time() + 120
    while not done and time.time() < deadline:
        time.sleep(0.01)
    assert done, "no task finished"
    # SIGKILL one worker process while tasks remain (its finished results die with it).
    victim = sorted(pids.values())[0]
    os.kill(victim, signal.SIGKILL)
    killed_at = len(done)
    t.join(timeout=300)
    with pytest.raises(ProcessLookupError):
        os.kill(victim, 0)  # it did die
    assert not t.is_alive()
    assert killed_at < 16, "the run ended before the kill"
    pd.testing.assert_frame_equal(result["table"], pd.read_csv(want), check_exact=True)
    # Every task left its resume file.
    assert len(list(resume.glob("frames-*.json"))) == 16
    client.wait_for_workers(2, timeout=120)  # the nanny restarted it, for the next tests


def test_resume_files_are_read_back_not_recomputed(root, tmp_path):
    resume = tmp_path / "resume"
    first = hd.frames(root / DUMP, None, frames="20:22", chunk=1, resume=resume)
    (f,) = sorted(resume.glob("frames-00000020-*.json"))
    d = json.loads(f.read_text())
    row = d["rows"][0]
    row[2] = row[2].replace(",ok,", ",planted,", 1)
    f.write_text(json.dumps(d))
    again = hd.frames(root / DUMP, None, frames="20:22", chunk=1, resume=resume, errors="return")
    assert list(again["status"]) == ["planted", "ok"]
    # Other options: another key, so the planted file is not used.
    other = hd.frames(root / DUMP, None, frames="20:22", chunk=1, resume=resume, theorems=False)
    assert list(other["status"]) == ["ok", "ok"]
    assert list(first["status"]) == ["ok", "ok"]


def test_ensemble_one_task_per_chain_equals_the_local_run(client, root):
    p = hyperstat.read(root / "fixtures/dense-200.json")
    opts = dict(samples=30, burn=5, seed=7)
    local = hyperstat.ensemble(p, 1.0, chains=3, **opts)
    assert local["summary"]["status"] == "sampled"
    got = hd.ensemble(p, 1.0, client, chains=3, **opts)
    for key in ("forces", "observables", "loop_sums"):
        assert got[key].shape == local[key].shape
        assert got[key].tobytes() == local[key].tobytes(), key
    assert got["contacts"] == local["contacts"]
    assert len(got["summaries"]) == 3
    # The summary across the chains (R̂, ESS, the contacts' convergence, the counters) is the
    # one-machine run's, key by key, but for the clocks.
    def unclocked(s):
        return {k: v for k, v in s.items() if k not in ("time_s", "time_setup_s")}

    assert unclocked(got["summary"]) == unclocked(local["summary"])
    assert got["summary"]["chains"] == 3 and got["summaries"][0]["chains"] == 1
    assert got["summary"]["rhat_rank_max"] != got["summaries"][0]["rhat_rank_max"]
    with pytest.raises(hyperstat.InputError):
        hd.ensemble(p, 1.0, client, chains=3, ess=100, **opts)


def test_sweeps_one_task_per_preset_equal_the_local_sweeps(client, tmp_path):
    opts = dict(quick=True, n=40, stages=2, max_steps=3000, max_time=1e-9)
    got = hd.sweeps(tmp_path / "dask", [1, 2], client, **opts)
    from test_slurm import unclocked

    for t in (1, 2):
        local = hyperstat.sweep(tmp_path / f"local-{t}", test=t, **opts)
        assert unclocked(got[t]) == unclocked(local)
        stages = sorted((tmp_path / "dask" / f"test-{t:02d}").glob("stage-*.json"))
        assert len(stages) == 2
        for f in stages:
            g = json.loads(f.read_text())
            l = json.loads((tmp_path / f"local-{t}" / f.name).read_text())
            assert unclocked(g) == unclocked(l), f.name


def test_jam_sweeps_one_task_per_seed_equal_the_local_ladders(client, tmp_path):
    opts = dict(grains=24, pressure=10.0, mus=[1.0, 0.1], relax="fire")
    got = hd.jam_sweeps(tmp_path / "dask", [3, 4], client, **opts)
    import test_slurm

    def unclocked(v):  # the jamming records' clock is `wall_s`
        v = test_slurm.unclocked(v)
        if isinstance(v, list):
            return [{k: x for k, x in r.items() if k != "wall_s"} for r in v]
        return v

    assert set(got) == {3, 4}
    for s in (3, 4):
        local = hyperstat.jam_sweep(tmp_path / f"local-{s}", seed=s, **opts)
        assert len(local) == 2 and all(r["jammed"] for r in local)
        assert unclocked(got[s]) == unclocked(local)
        for f in sorted((tmp_path / "dask" / f"seed-{s:03d}").glob("stage-*.json")):
            g = json.loads(f.read_text())
            l = json.loads((tmp_path / f"local-{s}" / f.name).read_text())
            assert unclocked(g) == unclocked(l), f.name
    # Two seeds are two ladders, not one run twice.
    assert [r["phi"] for r in got[3]] != [r["phi"] for r in got[4]]
    with pytest.raises(hyperstat.InputError, match="seeds"):
        hd.jam_sweeps(tmp_path / "x", [3, 3], client, **opts)
    with pytest.raises(hyperstat.InputError, match="pressures"):
        hyperstat.jam_sweep(tmp_path / "y", pressure=10.0, pressures=[1.0, 2.0], mu=0.1)
    with pytest.raises(hyperstat.InputError, match="relax"):
        hyperstat.jam_sweep(tmp_path / "z", pressure=10.0, relax="gentle")


def test_the_guides_dask_recipe_runs(root):
    """The recipe of docs/guide/src/cluster.md, run as it is from the repository's root."""
    text = (root / "docs/guide/src/cluster.md").read_text()
    block = text.split("<!-- dask-recipe -->\n```python\n", 1)[1].split("```", 1)[0]
    p = subprocess.run([sys.executable, "-c", block], cwd=root, capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stderr
    lines = p.stdout.strip().splitlines()
    assert lines[0].split() == ["frame", "timestep", "z_mean", "odd_loops", "status"]
    assert [l.split()[0] for l in lines[1:]] == ["23", "24", "25"]
    assert all(l.split()[-1] == "ok" for l in lines[1:])


def test_the_guides_sbatch_script_is_the_one_the_tests_run(root):
    text = (root / "docs/guide/src/cluster.md").read_text()
    script = (root / "examples/slurm/frames.sbatch").read_text()
    assert f"```sh\n{script}```" in text
