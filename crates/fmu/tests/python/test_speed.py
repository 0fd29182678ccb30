"""Speed (reported, no target): the Fig. 14 co-simulation through fmpy at 10 ms to standstill,
five times (reset between; instantiation not timed), against `absbench run`'s wall time for the
same scenario. Prints the figures; the native run in-process (no process start-up, no files) is
the criterion bench `cargo bench -p absbench-fmu --bench overhead`."""

import statistics
import time

from conftest import STEP_S
from fmu_unit import Unit, cosimulate


def test_report_cosimulation_wall_time(fmus, native_runs, capsys):
    _, _, native_wall = native_runs("paper-fuzzy")
    bench = Unit(fmus[("bench", "fig14", "2")], "bench")
    ctrl = Unit(fmus[("controller", "paper-fuzzy", "2")], "ctrl")
    walls = []
    try:
        for u in (bench, ctrl):
            u.instantiate()
        for _ in range(5):
            for u in (bench, ctrl):
                u.initialize()
            t0 = time.perf_counter()
            samples = cosimulate(bench, ctrl, STEP_S, 10.0)
            walls.append(time.perf_counter() - t0)
            for u in (bench, ctrl):
                u.reset()
    finally:
        bench.close()
        ctrl.close()
    n = len(samples)
    best, median = min(walls), statistics.median(walls)
    with capsys.disabled():
        print(
            f"\nFMU co-simulation of Fig. 14 (FMI 2.0, fmpy, {n} steps of 10 ms to standstill), "
            f"5 runs: best {best * 1e3:.1f} ms, median {median * 1e3:.1f} ms "
            f"({best / n * 1e6:.1f} us per step); `absbench run` (whole process, trace and "
            f"summary written): {native_wall * 1e3:.1f} ms"
        )
    assert n > 300
    assert all(w > 0 for w in walls)
