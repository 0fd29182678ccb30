"""Spreads an absbench sweep over a Dask cluster (dask.distributed).

    python python/examples/dask_sweep.py SPEC.toml --out runs.parquet [--scheduler ADDRESS]
                                         [--workers 2] [--batch 32]

The run indices of the spec are cut into batches; each Dask task takes one batch and, for each of
its runs, builds the run's scenario from the spec, calls ``absbench.run`` on it (in memory, no
trace) and turns the summary into the run's row. The rows come back to the client, which puts
them in run-index order and writes them to one Parquet file: the same rows as
``absbench sweep run SPEC.toml`` writes under ``runs/``.

Without ``--scheduler`` it starts a ``LocalCluster`` (processes, one thread each) on this
machine; with it, it connects to a running scheduler (``dask scheduler`` / ``dask worker``, or
dask-jobqueue on a cluster). Every worker needs ``absbench`` installed and the spec and its
base scenario readable at the same path.
"""

from __future__ import annotations

import argparse
import os
import sys
from typing import Iterable, List

import pyarrow as pa
import pyarrow.parquet as pq

import absbench


def run_batch(spec_path: str, run_indices: List[int]) -> List[dict]:
    """One Dask task: runs a batch of the sweep's runs with ``absbench.run``; their rows."""
    spec = absbench.SweepSpec(spec_path)
    rows = []
    for i in run_indices:
        try:
            text = spec.scenario(i)
        except absbench.Error:
            rows.append(spec.row(i))  # an invalid scenario is a failed row, as in the CLI
            continue
        summary, _ = absbench.run(text, path=spec.scenario_path, trace=False)
        rows.append(spec.row(i, summary))
    return rows


def batches(indices: Iterable[int], size: int) -> List[List[int]]:
    """Consecutive batches of ``size`` run indices."""
    out: List[List[int]] = []
    for i in indices:
        if not out or len(out[-1]) == size:
            out.append([])
        out[-1].append(i)
    return out


def dask_sweep(client, spec_path: str, *, batch: int = 32, shard=None) -> pa.Table:
    """Runs the sweep (or shard ``(I, N)`` of it) on the cluster behind ``client``; the runs
    table in run-index order."""
    spec_path = os.path.abspath(spec_path)
    spec = absbench.SweepSpec(spec_path)  # a bad spec fails here, before any task
    i, n = shard or (1, 1)
    todo = range(i - 1, spec.runs, n)
    futures = [
        client.submit(run_batch, spec_path, b, pure=False) for b in batches(todo, batch)
    ]
    rows = [row for rows in client.gather(futures) for row in rows]
    rows.sort(key=lambda r: r["run_index"])
    return spec.table(rows)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("spec", help="the sweep spec (TOML)")
    ap.add_argument("--out", required=True, help="the Parquet file of the rows")
    ap.add_argument("--scheduler", help="address of a running Dask scheduler")
    ap.add_argument("--workers", type=int, default=2, help="LocalCluster workers (default 2)")
    ap.add_argument("--batch", type=int, default=32, help="runs per task (default 32)")
    a = ap.parse_args(argv)

    from dask.distributed import Client, LocalCluster

    try:
        absbench.SweepSpec(a.spec)
    except absbench.Error as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    if a.scheduler:
        client = Client(a.scheduler)
        cluster = None
    else:
        cluster = LocalCluster(n_workers=a.workers, threads_per_worker=1, processes=True)
        client = Client(cluster)
    try:
        table = dask_sweep(client, a.spec, batch=a.batch)
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
    pq.write_table(table, a.out)
    failed = sum(1 for s in table.column("status").to_pylist() if s != "completed")
    print(f"{table.num_rows} runs ({failed} failed) → {a.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
