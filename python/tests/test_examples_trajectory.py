"""The examples run, and a LAMMPS trajectory reads frame by frame."""

import json
import subprocess
import sys

import numpy as np
import pytest

import hyperstat
from test_report import strip_times


@pytest.mark.parametrize("example", ["quickstart.py", "lammps_trajectory.py"])
def test_example_runs(root, tmp_path, example):
    png = tmp_path / "fig.png"
    p = subprocess.run([sys.executable, str(root / "examples/python" / example), "--png", str(png)], capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stderr
    assert "<Z>" in p.stdout
    try:
        import matplotlib  # noqa: F401
    except ImportError:
        assert "matplotlib is not installed" in p.stdout
    else:
        assert png.stat().st_size > 10_000


def test_trajectory_frames_and_last_frame(root, tmp_path):
    f = root / "fixtures/trajectory/settle-300.dump"
    frames = hyperstat.read_trajectory(f)
    steps = [json.loads(p.meta_json)["timestep"] for p in frames]
    assert steps == list(range(0, 100_001, 4000))
    assert all(len(p) == 300 for p in frames)
    # The last frame is what `read` (and the CLI) takes from the file.
    last = hyperstat.read(f)
    assert np.array_equal(frames[-1].x, last.x) and np.array_equal(frames[-1].y, last.y)
    want = strip_times(last.analyze().to_dict())
    assert strip_times(frames[-1].analyze().to_dict()) == want
    # Frames move: the first and the last differ.
    assert not np.array_equal(frames[0].y, frames[-1].y)
    # A truncated trajectory: its complete frames read, then the error names the file.
    text = f.read_text()
    cut = tmp_path / "cut.dump"
    cut.write_text(text[: len(text) // 2])
    with pytest.raises(hyperstat.InputError) as e:
        hyperstat.read_trajectory(cut)
    assert "cut.dump" in str(e.value)
    with pytest.raises(hyperstat.InputError):
        hyperstat.read_trajectory(root / "fixtures/dense-1681.json")
