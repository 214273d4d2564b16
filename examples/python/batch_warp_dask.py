"""Warp every job of a manifest on a Dask cluster — the same code on a laptop and a cluster.

The manifest is the one `morphkit batch` reads: JSON lines, one job a line,

    {"image": "a.jpg", "from": "a.pts", "to": "a_smile.pts", "output": "a.png", "method": "tps"}

or, for a file named *.csv, CSV with a header naming the columns:

    image,from,to,output,method
    a.jpg,a.pts,a_smile.pts,a.png,tps

(paths relative to the manifest's folder; outputs to --output-dir when given). Each Dask
task runs one job with `morphkit.run_job` (the library's batch job: the GIL released, the
output written atomically); its InputError is the job's failure. A job whose output exists is skipped, so a re-run does only
what is left; a job that fails is reported with its message and does not stop the others.
The report is `morphkit batch`'s: one `error: MANIFEST line N: message` line per failure on
stderr, then `N written, N skipped (output exists), N failed` on stdout, and when a job
failed `error: N of M jobs failed (listed above)` on stderr and exit code 2.

    python examples/python/batch_warp_dask.py jobs.jsonl                  # a local cluster
    python examples/python/batch_warp_dask.py jobs.jsonl --workers 8
    python examples/python/batch_warp_dask.py jobs.jsonl --scheduler tcp://10.0.0.5:8786

With --scheduler, every worker must see the manifest's files at the same paths (a shared
file system) and have morphkit installed.
"""

from __future__ import annotations

import argparse
import sys
from dataclasses import dataclass, field

import morphkit


@dataclass
class Report:
    jobs: int = 0
    done: int = 0
    skipped: int = 0
    failures: list[tuple[int, str]] = field(default_factory=list)

    def line(self) -> str:
        return f"{self.done} written, {self.skipped} skipped (output exists), {len(self.failures)} failed"


def run_batch(manifest: str, client, output_dir: str | None = None) -> Report:
    """Maps the manifest's jobs over the Dask `client`, one task per job
    (`morphkit.run_job`, importable on every worker); returns the tally and the failures,
    by manifest line, each with its message."""
    from dask.distributed import wait

    jobs = morphkit.read_manifest(manifest, output_dir)
    futures = client.map(morphkit.run_job, jobs, manifest=str(manifest), pure=False)
    wait(futures)
    report = Report(jobs=len(jobs))
    for job, future in zip(jobs, futures):
        if future.status == "finished":
            if future.result() == "done":
                report.done += 1
            else:
                report.skipped += 1
            continue
        error = future.exception()
        if isinstance(error, morphkit.InputError):
            message = str(error)  # "MANIFEST line N: …", as `morphkit batch` reports it
        else:  # not the input: a lost worker, a bug; reported all the same
            message = f"{manifest} line {job['line']}: {type(error).__name__}: {error}"
        report.failures.append((job["line"], message))
    report.failures.sort()
    return report


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("manifest", help="JSON lines, one job a line; or CSV with a header (*.csv)")
    p.add_argument("--scheduler", help="address of a running Dask scheduler (default: a local cluster)")
    p.add_argument("--workers", type=int, default=2, help="worker processes of the local cluster")
    p.add_argument("--output-dir", help="folder for relative outputs (default: the manifest's)")
    args = p.parse_args(argv)

    from dask.distributed import Client, LocalCluster

    if args.output_dir:
        import os

        os.makedirs(args.output_dir, exist_ok=True)
    if args.scheduler:
        client = Client(args.scheduler)
        cluster = None
    else:
        cluster = LocalCluster(n_workers=args.workers, threads_per_worker=1, processes=True, dashboard_address=None)
        client = Client(cluster)
    try:
        report = run_batch(args.manifest, client, args.output_dir)
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
    for _, message in report.failures:
        print(f"error: {message}", file=sys.stderr)
    print(report.line())
    if report.failures:
        print(f"error: {len(report.failures)} of {report.jobs} jobs failed (listed above)", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
