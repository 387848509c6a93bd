"""The frames of a trajectory on Dask workers that Slurm starts (dask-jobqueue's SLURMCluster).

    python examples/slurm/dask_slurm.py DUMP SPEC OUT.csv [--jobs N] [--queue PARTITION]

Each Slurm job runs one Dask worker process (one core); the client (this script) indexes
nothing itself: a worker finds where each snapshot starts, and each task reads its own frames.
The table written to OUT.csv is the series of `hyperstat analyze DUMP --frames SPEC --series`,
bit for bit. The workers run this Python (`sys.executable`), so hyperstat, dask and pandas must
be installed where every node sees them.
"""

import argparse
import sys
import tempfile

from dask.distributed import Client
from dask_jobqueue import SLURMCluster

import hyperstat.dask as hd


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("dump")
    ap.add_argument("spec")
    ap.add_argument("out")
    ap.add_argument("--jobs", type=int, default=2, help="Slurm jobs, one worker process each")
    ap.add_argument("--queue", default=None, help="the partition (default: Slurm's default)")
    ap.add_argument("--mu", type=float, default=None, help="the cone check at μ, as analyze --mu")
    a = ap.parse_args()
    logs = tempfile.mkdtemp(prefix="hyperstat-dask-")
    cluster = SLURMCluster(
        cores=1,
        processes=1,
        memory="1GB",
        walltime="00:30:00",
        queue=a.queue,
        python=sys.executable,
        log_directory=logs,
        # Each worker one thread: the analysis releases the GIL but a task uses one core.
        worker_extra_args=["--nthreads", "1"],
    )
    try:
        cluster.scale(jobs=a.jobs)
        with Client(cluster) as client:
            client.wait_for_workers(a.jobs, timeout=300)
            opts = {} if a.mu is None else {"mu": a.mu}
            # series=: the command line's CSV, byte for byte.
            table = hd.frames(a.dump, client, frames=a.spec, errors="return", chunk=1, series=a.out, **opts)
            print(f"{len(table)} frames on {len(client.scheduler_info()['workers'])} Slurm-started workers", file=sys.stderr)
    finally:
        cluster.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())
