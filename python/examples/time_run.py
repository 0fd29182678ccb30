"""Times absbench.run from Python against the same runs done in Rust alone.

    python python/examples/time_run.py [SCENARIO ...] [--repeat N]

For each scenario: N runs through `absbench.run` (load, run, summary dict, pyarrow trace) and N
runs of the same work inside the extension without touching Python objects (load, run,
summary), both in the same optimised build. The two are timed alternately, one run at a time, in
CPU time of the calling thread (`time.thread_time`: user + system, page faults included; the run
stays on this thread) so that other work on a shared machine does not count, and in wall time;
the fastest of each and the medians are compared.
"""

import argparse
import statistics
import time

import absbench
from absbench import _native


def timed(f):
    """(CPU time of this thread, wall time) of one call, s."""
    c0, w0 = time.thread_time(), time.perf_counter()
    f()
    return time.thread_time() - c0, time.perf_counter() - w0


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("scenarios", nargs="*", default=["scenarios/paper/fig14-dry-wet.toml"])
    ap.add_argument("--repeat", type=int, default=40)
    a = ap.parse_args()
    print(f"{'scenario':40} {'':>11} {'rows':>7} {'python ms':>10} {'rust ms':>9} {'ratio':>6}")
    for path in a.scenarios:
        kind, source, label = absbench.scenario_source(path)
        _, trace = absbench.run(path)

        py, rs = [], []
        for _ in range(a.repeat):
            py.append(timed(lambda: absbench.run(path)))
            rs.append(timed(lambda: _native.time_rust_runs(kind, source, label, 1)))
        for clock, k in (("cpu", 0), ("wall", 1)):
            for what, f in (("min", min), ("median", statistics.median)):
                p, r = f(t[k] for t in py), f(t[k] for t in rs)
                print(f"{path:40} {clock + ' ' + what:>11} {trace.num_rows:7} "
                      f"{p * 1e3:10.2f} {r * 1e3:9.2f} {p / r:6.3f}")


if __name__ == "__main__":
    main()
