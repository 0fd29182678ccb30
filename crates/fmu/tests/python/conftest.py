"""Fixtures of the FMU tests: the `absbench` binary, the FMUs it exports (every controller kind and
the Fig. 14 bench, FMI 2.0 and 3.0) and the native run they are compared with.

Environment: ABSBENCH_BIN (default target/debug/absbench), ABSBENCH_FMU_LIBRARY (default: the
library beside the binary, as `absbench fmu export` finds it).
"""

from __future__ import annotations

import csv
import json
import os
import pathlib
import subprocess
import sys
import time

import pytest

sys.path.insert(0, str(pathlib.Path(__file__).parent))

ROOT = pathlib.Path(__file__).resolve().parents[4]
FIG14 = ROOT / "scenarios" / "paper" / "fig14-dry-wet.toml"
KINDS = ["none", "paper-fuzzy", "bang-bang", "pi", "bosch", "oracle", "fuzzy-tuned"]
VERSIONS = ["2", "3"]
STEP_S = 0.01


def absbench_bin():
    return os.environ.get("ABSBENCH_BIN", str(ROOT / "target" / "debug" / "absbench"))


def run_absbench(*args, check=True):
    p = subprocess.run(
        [absbench_bin(), *map(str, args)], capture_output=True, text=True, cwd=ROOT
    )
    if check and p.returncode != 0:
        raise AssertionError(f"absbench {' '.join(map(str, args))}: exit {p.returncode}\n{p.stderr}")
    return p


@pytest.fixture(scope="session")
def fmus(tmp_path_factory):
    """{("controller", kind, version) | ("bench", "fig14", version): path}, exported by the CLI
    (four exports at a time)."""
    from concurrent.futures import ThreadPoolExecutor

    out = tmp_path_factory.mktemp("fmus")
    jobs = {}
    for v in VERSIONS:
        for kind in KINDS:
            p = out / f"controller-{kind}-fmi{v}.fmu"
            jobs[("controller", kind, v)] = (
                ["fmu", "export", "controller", "--kind", kind, "--fmi", v, "--out", p],
                p,
            )
        p = out / f"bench-fig14-fmi{v}.fmu"
        jobs[("bench", "fig14", v)] = (["fmu", "export", "bench", FIG14, "--fmi", v, "--out", p], p)
    with ThreadPoolExecutor(max_workers=4) as pool:
        list(pool.map(lambda job: run_absbench(*job[0]), jobs.values()))
    return {key: p for key, (_, p) in jobs.items()}


def read_trace(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    header = rows[0]
    cols = {name: [float(r[i]) for r in rows[1:]] for i, name in enumerate(header)}
    return cols


@pytest.fixture(scope="session")
def native_runs(tmp_path_factory):
    """`absbench run` of Fig. 14 per controller kind: {kind: (summary, trace columns, wall s)}."""
    out = tmp_path_factory.mktemp("runs")
    cache = {}

    def get(kind):
        if kind not in cache:
            d = out / kind
            t0 = time.perf_counter()
            run_absbench("run", FIG14, "--controller", kind, "--no-plots", "--out", d)
            wall = time.perf_counter() - t0
            summary = json.loads((d / "summary.json").read_text())
            cache[kind] = (summary, read_trace(d / "trace.csv"), wall)
        return cache[kind]

    return get


@pytest.fixture(scope="session")
def exact_runs(tmp_path_factory):
    """`absbench run` of Fig. 14 per kind with the trace in Parquet (every value at full precision,
    for the bit-for-bit comparison; trace.csv has 9 significant digits): {kind: columns}."""
    import pyarrow.parquet as pq

    out = tmp_path_factory.mktemp("exact")
    cache = {}

    def get(kind):
        if kind not in cache:
            d = out / kind
            run_absbench("run", FIG14, "--controller", kind, "--no-plots", "--format", "parquet", "--out", d)
            cache[kind] = pq.read_table(d / "trace.parquet").to_pydict()
        return cache[kind]

    return get
