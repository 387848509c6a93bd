"""A single-node Slurm cluster started by this module (examples/slurm/local-cluster.sh: munge,
slurmctld and slurmd on localhost), running the guide's job-array scripts and dask-jobqueue's
SLURMCluster. Each result equals the one-machine run's, byte for byte.

Needs Debian's slurm-wlm and munge and root (slurmd starts the jobs); elsewhere the tests are
skipped, unless HYPERSTAT_REQUIRE_SLURM=1 (CI sets it), which makes a missing Slurm a failure."""

import json
import os
import shutil
import subprocess
import sys

import pytest

DUMP = "fixtures/trajectory/settle-300.dump"
# Wall-clock figures, the only values two runs of the same work do not share.
CLOCK = {"time_s", "wall_time_s", "particle_steps_per_s"}


def unclocked(v):
    if isinstance(v, dict):
        return {k: unclocked(x) for k, x in v.items() if k not in CLOCK}
    if isinstance(v, list):
        return [unclocked(x) for x in v]
    return v


def _why_not() -> str:
    if not (shutil.which("slurmctld") and shutil.which("slurmd") and shutil.which("munged")):
        return "slurm-wlm and munge are not installed (apt-get install -y slurm-wlm munge)"
    if os.geteuid() != 0:
        return "the single-node cluster's slurmd must run as root"
    return ""


@pytest.fixture(scope="module")
def slurm(root, cli, tmp_path_factory):
    why = _why_not()
    if why:
        if os.environ.get("HYPERSTAT_REQUIRE_SLURM") == "1":
            pytest.fail(f"HYPERSTAT_REQUIRE_SLURM=1 but {why}")
        pytest.skip(why)
    d = tmp_path_factory.mktemp("slurm")
    script = str(root / "examples/slurm/local-cluster.sh")
    subprocess.run(["bash", script, "start", str(d / "cluster")], check=True, timeout=120)
    env = dict(os.environ, SLURM_CONF=str(d / "cluster" / "slurm.conf"), HYPERSTAT=cli)
    try:
        yield env, d
    finally:
        subprocess.run(["bash", script, "stop", str(d / "cluster")], timeout=60)


def test_the_frames_job_array_and_its_merge_equal_one_run(slurm, root, cli):
    env, d = slurm
    work = d / "frames"
    work.mkdir()
    one = work / "one.csv"
    subprocess.run([cli, "analyze", str(root / DUMP), "--frames", "2:26", "--series", str(one), "--allow-disconnected", "--quiet"], check=True)
    p = subprocess.run(
        ["bash", str(root / "examples/slurm/submit-frames.sh"), "--wait", str(root / DUMP), "2:26", "3", str(work / "out"), "--allow-disconnected"],
        cwd=work, env=env, capture_output=True, text=True, timeout=600,
    )
    assert p.returncode == 0, p.stdout + p.stderr + "".join(f.read_text() for f in work.glob("*.out"))
    assert (work / "out/series.csv").read_bytes() == one.read_bytes()
    # Three array tasks ran, each its shard.
    assert sorted(f.name for f in (work / "out").glob("shard-*.csv")) == ["shard-0.csv", "shard-1.csv", "shard-2.csv"]
    merge_logs = list(work.glob("hyperstat-merge-*.out"))
    assert len(merge_logs) == 1 and "3 shards merged" in merge_logs[0].read_text()


def test_a_failed_array_task_cancels_the_merge(slurm, root):
    env, d = slurm
    work = d / "failing"
    work.mkdir()
    # A missing dump fails every array task, so the merge job (afterok) never runs.
    p = subprocess.run(
        ["bash", str(root / "examples/slurm/submit-frames.sh"), "--wait", str(work / "missing.dump"), "all", "2", str(work / "out")],
        cwd=work, env=env, capture_output=True, text=True, timeout=600,
    )
    assert p.returncode != 0
    assert not (work / "out/series.csv").exists()


def test_the_sweeps_job_array_equals_one_machine(slurm, root, cli):
    env, d = slurm
    work = d / "sweeps"
    work.mkdir()
    opts = ["--quick", "--n", "40", "--stages", "2", "--max-steps", "3000", "--max-time", "1e-9"]
    p = subprocess.run(
        ["sbatch", "--wait", "--array=1-2", str(root / "examples/slurm/sweeps.sbatch"), str(work / "out"), *opts],
        cwd=work, env=env, capture_output=True, text=True, timeout=600,
    )
    assert p.returncode == 0, p.stdout + p.stderr
    for t in (1, 2):
        local = work / f"local-{t}"
        subprocess.run([cli, "sweep", "--test", str(t), "--out", str(local), *opts], check=True, capture_output=True)
        stages = sorted(local.glob("stage-*.json"))
        assert len(stages) == 2
        for f in stages:
            got = json.loads((work / "out" / f"test-{t:02d}" / f.name).read_text())
            assert unclocked(got) == unclocked(json.loads(f.read_text())), f.name


def test_the_jam_seeds_job_array_equals_one_machine(slurm, root, cli):
    env, d = slurm
    work = d / "jam"
    work.mkdir()
    opts = ["--grains", "24", "--pressure", "10", "--mus", "1,0.1", "--relax", "fire"]
    p = subprocess.run(
        ["sbatch", "--wait", "--array=3-4", str(root / "examples/slurm/jam-seeds.sbatch"), str(work / "out"), *opts],
        cwd=work, env=env, capture_output=True, text=True, timeout=600,
    )
    assert p.returncode == 0, p.stdout + p.stderr
    for s in (3, 4):
        local = work / f"local-{s}"
        subprocess.run([cli, "jam-sweep", "--seed", str(s), "--out", str(local), *opts], check=True, capture_output=True)
        stages = sorted(local.glob("stage-*.json"))
        assert len(stages) == 2
        for f in stages:
            got = json.loads((work / "out" / f"seed-{s:03d}" / f.name).read_text())
            assert unclocked(got) == unclocked(json.loads(f.read_text())), f.name


def test_dask_jobqueue_slurmcluster_runs_the_dask_recipe(slurm, root, cli):
    pytest.importorskip("dask_jobqueue")
    env, d = slurm
    work = d / "jobqueue"
    work.mkdir()
    one = work / "one.csv"
    subprocess.run([cli, "analyze", str(root / DUMP), "--frames", "16:26", "--series", str(one), "--mu", "0.5", "--quiet"], check=True)
    out = work / "dask.csv"
    p = subprocess.run(
        [sys.executable, str(root / "examples/slurm/dask_slurm.py"), str(root / DUMP), "16:26", str(out), "--jobs", "2", "--mu", "0.5"],
        cwd=work, env=env, capture_output=True, text=True, timeout=600,
    )
    assert p.returncode == 0, p.stdout + p.stderr
    assert "on 2 Slurm-started workers" in p.stderr
    assert out.read_bytes() == one.read_bytes()
