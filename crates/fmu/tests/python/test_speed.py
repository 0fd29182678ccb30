"""Speed (reported, no target): the 10-s Fig. 14 co-simulation through fmpy at 10 ms against
`absbench run`'s wall time for the same scenario. Prints the figures."""

import time

from conftest import STEP_S
from fmu_unit import Unit, cosimulate


def test_report_cosimulation_wall_time(fmus, native_runs, capsys):
    _, _, native_wall = native_runs("paper-fuzzy")
    bench = Unit(fmus[("bench", "fig14", "2")], "bench")
    ctrl = Unit(fmus[("controller", "paper-fuzzy", "2")], "ctrl")
    try:
        for u in (bench, ctrl):
            u.instantiate()
            u.initialize()
        t0 = time.perf_counter()
        samples = cosimulate(bench, ctrl, STEP_S, 10.0)
        wall = time.perf_counter() - t0
    finally:
        bench.close()
        ctrl.close()
    with capsys.disabled():
        print(
            f"\nFMU co-simulation of Fig. 14 (FMI 2.0, fmpy, {len(samples)} steps of 10 ms to "
            f"standstill): {wall * 1e3:.1f} ms; `absbench run` (whole process, trace and summary "
            f"written): {native_wall * 1e3:.1f} ms"
        )
    assert samples
