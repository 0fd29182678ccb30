"""Times absbench.run from Python against the same runs done in Rust alone.

    python python/examples/time_run.py [SCENARIO ...] [--repeat N]

For each scenario: N runs through `absbench.run` (load, run, summary dict, pyarrow trace) and N
runs of the same work inside the extension without touching Python objects (load, run,
summary), both in the same optimised build. The two are timed alternately, one run at a time, and
the fastest of each is compared (the least disturbed by other work on the machine); medians too.
"""

import argparse
import statistics
import time

import absbench
from absbench import _native


def timed(f):
    t0 = time.perf_counter()
    f()
    return time.perf_counter() - t0


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("scenarios", nargs="*", default=["scenarios/paper/fig14-dry-wet.toml"])
    ap.add_argument("--repeat", type=int, default=40)
    a = ap.parse_args()
    print(f"{'scenario':40} {'':>6} {'rows':>7} {'python ms':>10} {'rust ms':>9} {'ratio':>6}")
    for path in a.scenarios:
        kind, source, label = absbench.scenario_source(path)
        _, trace = absbench.run(path)

        py, rs = [], []
        for _ in range(a.repeat):
            py.append(timed(lambda: absbench.run(path)))
            rs.append(_native.time_rust_runs(kind, source, label, 1))
        for what, f in (("min", min), ("median", statistics.median)):
            p, r = f(py), f(rs)
            print(f"{path:40} {what:>6} {trace.num_rows:7} {p * 1e3:10.2f} {r * 1e3:9.2f} {p / r:6.3f}")


if __name__ == "__main__":
    main()
