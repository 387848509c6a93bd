#!/usr/bin/env python3
"""Compare two hyperstat binaries' reports on every fixture, key by key, times aside.

    python3 benches/same_reports.py OLD_BINARY NEW_BINARY [-- EXTRA ANALYZE FLAGS]

Runs `analyze FIXTURE --json -` (and with `--loops both`) with each binary and prints every
key whose value differs (keys naming a time are left out: `time`, `time_s`, `time_ms`,
`seconds`). Exit status 1 when some report differs, 0 when all are equal.
"""
import json
import pathlib
import subprocess
import sys

TIME_KEYS = {"time", "time_s", "time_ms", "seconds", "times", "elapsed_s"}


def strip(o):
    if isinstance(o, dict):
        return {k: strip(v) for k, v in o.items() if k not in TIME_KEYS}
    if isinstance(o, list):
        return [strip(v) for v in o]
    return o


def diff(a, b, path=""):
    if type(a) is not type(b):
        yield path, a, b
    elif isinstance(a, dict):
        for k in sorted(set(a) | set(b)):
            if k not in a or k not in b:
                yield f"{path}.{k}", a.get(k, "<absent>"), b.get(k, "<absent>")
            else:
                yield from diff(a[k], b[k], f"{path}.{k}")
    elif isinstance(a, list):
        if len(a) != len(b):
            yield f"{path}[len]", len(a), len(b)
        for i, (x, y) in enumerate(zip(a, b)):
            yield from diff(x, y, f"{path}[{i}]")
    elif a != b:
        yield path, a, b


def report(binary, args):
    out = subprocess.run([binary, "analyze", *args, "--json", "-", "--quiet"], capture_output=True)
    if out.returncode != 0:
        return {"exit": out.returncode, "stderr": out.stderr.decode(errors="replace").strip()}
    return strip(json.loads(out.stdout))


def main():
    old, new = sys.argv[1], sys.argv[2]
    extra = sys.argv[4:] if len(sys.argv) > 3 and sys.argv[3] == "--" else []
    root = pathlib.Path(__file__).resolve().parent.parent
    files = sorted(
        p for p in (root / "fixtures").rglob("*")
        if p.suffix in (".json", ".dump", ".txt") and "cone" not in p.parts
    )
    bad = 0
    for f in files:
        for mode in ([], ["--loops", "both"]):
            args = [str(f), *mode, *extra]
            d = list(diff(report(old, args), report(new, args)))
            if d:
                bad += 1
                print(f"{f.relative_to(root)} {' '.join(mode)}: {len(d)} keys differ")
                for path, a, b in d[:8]:
                    print(f"  {path}: {str(a)[:100]} -> {str(b)[:100]}")
    print(f"{len(files)} fixtures × 2 modes: {bad} reports differ")
    sys.exit(1 if bad else 0)


main()
