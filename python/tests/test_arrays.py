"""Packings from numpy arrays: the same analysis as from the file, and bad arrays refused."""

import json
import subprocess
import sys

import numpy as np
import pytest

import hyperstat
from test_report import strip_times


def without_source(d):
    d = strip_times(d)
    d["input"].pop("file")
    d["input"].pop("format")
    return d


def test_arrays_give_the_files_analysis(root):
    f = root / "fixtures/dense-1681.json"
    p = hyperstat.read(f)
    q = hyperstat.Packing(p.x, p.y, p.r, box=(0.0, 0.01, 0.0, None), ids=p.ids)
    assert q.source == "<arrays>" and len(q) == 1681 and q.boundary == "box"
    assert without_source(q.analyze(mu=0.3).to_dict()) == without_source(p.analyze(mu=0.3).to_dict())


def test_periodic_arrays_give_the_files_analysis(root):
    f = root / "fixtures/periodic/square-4x4.json"
    p = hyperstat.read(f)
    q = hyperstat.Packing(p.x, p.y, p.r, periodic=(0.0, 0.008, 0.0, 0.008))
    assert q.gravity == (0.0, 0.0)
    assert without_source(q.analyze().to_dict()) == without_source(p.analyze().to_dict())


def test_fixed_grains_give_the_files_analysis(root):
    f = root / "fixtures/boundaries/ring.json"
    doc = json.loads(f.read_text())
    fixed = np.array([bool(g.get("fixed", False)) for g in doc["grains"]])
    p = hyperstat.read(f)
    q = hyperstat.Packing(p.x, p.y, p.r, open=True, fixed=fixed, mu=0.5)
    assert without_source(q.analyze().to_dict()) == without_source(p.analyze().to_dict())


def test_listed_contacts_with_forces_are_used():
    # Three disks in a row on the floor of a box: the listed pair (0, 1) with its forces.
    x = np.array([0.001, 0.003, 0.007])
    y = np.array([0.001, 0.001, 0.001])
    r = np.array([0.001, 0.001, 0.001])
    contacts = np.array([[0, 1]], dtype=np.int64)
    forces = np.array([[0.0, 0.0]])
    p = hyperstat.Packing(x, y, r, box=(0.0, 0.008, 0.0, None), contacts=contacts, forces=forces)
    rep = p.analyze()
    c = rep.contacts
    assert c["forces_source"] == "file"
    assert rep.to_dict()["input"]["contacts_source"] == "file (grain-grain) + geometry (walls)"
    assert ((c["i_index"] == 0) & (c["j_index"] == 1)).sum() == 1


BAD = [
    (lambda a: dict(a, x=np.array([np.nan, 0.003])), "not finite"),
    (lambda a: dict(a, r=np.array([0.001, -0.001])), "radius must be > 0"),
    (lambda a: dict(a, y=np.array([0.001])), "y: length 1, but x has 2"),
    (lambda a: dict(a, x=np.array([1, 3], dtype=np.int64)), "x: dtype"),
    (lambda a: dict(a, x=np.array([0.001, 0.0, 0.003, 0.0])[::2]), "not contiguous"),
    (lambda a: dict(a, x=np.zeros((2, 1))), "x: expected a 1-dimensional array"),
    (lambda a: dict(a, x=[0.001, 0.003]), "x: expected a numpy array"),
    (lambda a: dict(a, x=np.array([], dtype=float), y=np.array([], dtype=float), r=np.array([], dtype=float)), "no grains"),
    (lambda a: dict(a, box=None), "exactly one of box="),
    (lambda a: dict(a, periodic=(0.0, 0.01, 0.0, 0.01)), "exactly one of box="),
    (lambda a: dict(a, box=(0.0, 0.01, 0.0)), "box: expected 4 numbers"),
    (lambda a: dict(a, box=(0.01, 0.0, 0.0, None)), "box"),
    (lambda a: dict(a, x=np.array([0.001, 0.5])), "outside the box"),
    (lambda a: dict(a, mass=np.array([1.0])), "mass: length 1"),
    (lambda a: dict(a, mass=np.array([1.0, -1.0])), "mass"),
    (lambda a: dict(a, ids=np.array([4, 4])), "duplicate grain id 4"),
    (lambda a: dict(a, contacts=np.array([[0, 5]])), "contacts[0]: grain index 5 is outside 0..2"),
    (lambda a: dict(a, contacts=np.array([[1, 1]])), "cannot touch itself"),
    (lambda a: dict(a, contacts=np.array([[0, 1], [1, 0]])), "listed twice"),
    (lambda a: dict(a, contacts=np.array([[0, 1]]), forces=np.array([[np.inf, 0.0]])), "forces[0]"),
    (lambda a: dict(a, contacts=np.array([[0, 1]]), forces=np.array([[1.0, 0.0], [1.0, 0.0]])), "forces: 2 rows"),
    (lambda a: dict(a, forces=np.array([[1.0, 0.0]])), "give contacts="),
    (lambda a: dict(a, contacts=np.array([0, 1])), "contacts: expected a 2-dimensional array"),
    (lambda a: dict(a, fixed=np.array([0.5, 0.5])), "fixed:"),
    (lambda a: dict(a, gravity=(0.0, float("nan"))), "gravity"),
    (lambda a: dict(a, density=-1.0), "density"),
    (lambda a: dict(a, mu=-0.1), "mu"),
    (lambda a: dict(a, x=np.array([1e300, 0.003]), box=(0.0, 1e301, 0.0, None)), "outside the supported range"),
]


@pytest.mark.parametrize("change,message", BAD, ids=[m for _, m in BAD])
def test_bad_arrays_raise_input_error(change, message):
    a = dict(x=np.array([0.001, 0.003]), y=np.array([0.001, 0.001]), r=np.array([0.001, 0.001]), box=(0.0, 0.01, 0.0, None))
    a = change(a)
    x, y, r = a.pop("x"), a.pop("y"), a.pop("r")
    with pytest.raises(hyperstat.InputError) as e:
        hyperstat.Packing(x, y, r, **a)
    assert message in str(e.value)
    assert isinstance(e.value, ValueError)


def test_bad_parameters_raise_input_error(root):
    p = hyperstat.read(root / "fixtures/triangle.json")
    for kw, message in [
        (dict(mu=-1.0), "mu"),
        (dict(loops="rings"), 'loops: "rings" is not one of faces, mcb, both'),
        (dict(gap_tol=float("nan")), "gap-tol"),
        (dict(mu_roll_min=True), "mu-roll-min"),
        (dict(method="magic"), "method"),
    ]:
        with pytest.raises(hyperstat.InputError) as e:
            p.analyze(**kw)
        assert message in str(e.value), (kw, str(e.value))
    with pytest.raises(TypeError):
        p.analyze(gap_tl=0.1)
    with pytest.raises(hyperstat.InputError):
        hyperstat.read(root / "fixtures/triangle.json", format="xml")
    with pytest.raises(hyperstat.InputError) as e:
        hyperstat.read(root / "no-such-file.json")
    assert "cannot read" in str(e.value)


def test_bad_input_never_crashes_the_interpreter(root, tmp_path):
    # A FIFO fed binary bytes, a directory, /dev/zero and a huge count in a dump: one
    # InputError each, in a child interpreter (which must not crash or hang).
    import os

    fifo = tmp_path / "fifo.json"
    os.mkfifo(fifo)
    dump = tmp_path / "huge.dump"
    dump.write_text("ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n999999999999\nITEM: BOX BOUNDS ff ff ff\n0 1\n0 1\n0 1\nITEM: ATOMS id x y radius\n1 0.5 0.5 0.1\n")
    code = f"""
import threading, hyperstat
def feed():
    with open({str(fifo)!r}, 'wb') as f:
        f.write(b'{{"format": \\0}}')
threading.Thread(target=feed).start()
for path in [{str(fifo)!r}, {str(tmp_path)!r}, '/dev/zero', {str(dump)!r}]:
    try:
        hyperstat.read(path).analyze()
        print('no error', path)
    except hyperstat.InputError as e:
        print('InputError', str(e)[:80])
"""
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert p.returncode == 0, p.stderr
    lines = p.stdout.strip().splitlines()
    assert len(lines) == 4 and all(l.startswith("InputError") for l in lines), lines


def test_generate_equals_cli_generate(cli, tmp_path):
    out = tmp_path / "g.json"
    subprocess.run([cli, "generate", "--grains", "500", "--seed", "4", "--out", str(out)], check=True, capture_output=True)
    want = hyperstat.read(out)
    got = hyperstat.generate(500, seed=4)
    assert np.array_equal(got.x, want.x) and np.array_equal(got.y, want.y) and np.array_equal(got.r, want.r)
    assert without_source(got.analyze().to_dict()) == without_source(want.analyze().to_dict())
    for bad in (dict(n=0), dict(n=10, r_min=1.0), dict(n=10, width=1e-6)):
        with pytest.raises(hyperstat.InputError):
            hyperstat.generate(**bad)
