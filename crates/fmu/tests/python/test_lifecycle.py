"""Lifecycle: 1,000 × instantiate, initialise, step, reset, free in one process without a leak
(resident memory from /proc/self/status before and after), and two instances in one process that
share nothing."""

import pytest

from conftest import STEP_S, VERSIONS
from fmu_unit import Unit

CYCLES = 1000
# Bound on the growth of the resident set over the 1,000 cycles, after 50 cycles of warm-up
# (allocator pools, fmpy's ctypes caches). One instance holds a scenario and a bench (tens of kB):
# a leak of one instance per cycle would show as tens of MB.
RSS_BOUND_KB = 4096


def rss_kb():
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith("VmRSS:"):
                return int(line.split()[1])
    raise RuntimeError("no VmRSS in /proc/self/status")


def cycle(u):
    u.instantiate()
    u.initialize()
    for k in range(3):
        if "pressure_cmd_pa" in u.names("input"):
            u.set(["pressure_cmd_pa"], [2e6])
        u.step(k * STEP_S, STEP_S)
    u.reset()
    u.initialize()
    u.free_instance()
    u.log.clear()


@pytest.mark.parametrize("key", [("bench", "fig14", v) for v in VERSIONS] + [("controller", "paper-fuzzy", v) for v in VERSIONS], ids=lambda k: "-".join(k))
def test_thousand_instances_do_not_leak(fmus, key):
    u = Unit(fmus[key], "cycle")
    try:
        for _ in range(50):
            cycle(u)
        before = rss_kb()
        for _ in range(CYCLES):
            cycle(u)
        after = rss_kb()
    finally:
        u.fmu.freeLibrary()
    growth = after - before
    print(f"{key}: RSS {before} kB -> {after} kB over {CYCLES} cycles ({growth:+d} kB)")
    assert growth < RSS_BOUND_KB, f"RSS grew by {growth} kB over {CYCLES} cycles"


def test_the_rss_measure_sees_instances_left_alive(fmus):
    """The measure can fail: 300 bench instances made and not freed show in the resident set."""
    u = Unit(fmus[("bench", "fig14", "2")], "alive")
    components = []
    try:
        cycle(u)
        before = rss_kb()
        for _ in range(300):
            u.instantiate()
            u.initialize()
            components.append(u.fmu.component)
        after = rss_kb()
    finally:
        for c in components:
            u.fmu.component = c
            u.free_instance()
        u.fmu.freeLibrary()
    print(f"300 live bench instances: RSS {before} kB -> {after} kB ({after - before:+d} kB)")
    assert after - before > RSS_BOUND_KB / 4, f"{after - before} kB for 300 live instances"


@pytest.mark.parametrize("v", VERSIONS)
def test_two_instances_are_independent(fmus, v):
    """Two instances of one library (the same extracted FMU: the OS loads it once), stepped in
    turn with different commands; the first gives exactly what it gives alone."""
    path = fmus[("bench", "fig14", v)]
    a = Unit(path, "a")
    b = Unit(path, "b", unzip_dir=a.dir)
    try:
        for u in (a, b):
            u.instantiate()
            u.initialize()
        for k in range(100):
            a.set(["pressure_cmd_pa"], [3e6])
            b.set(["pressure_cmd_pa"], [6e6])
            a.step(k * STEP_S, STEP_S)
            b.step(k * STEP_S, STEP_S)
        da, db = a.get1("belt_distance_m"), b.get1("belt_distance_m")
        b.close()
        a.reset()
        a.initialize()
        for k in range(100):
            a.set(["pressure_cmd_pa"], [3e6])
            a.step(k * STEP_S, STEP_S)
        alone = a.get1("belt_distance_m")
    finally:
        a.close()
    assert da == alone, f"instance a {da} m, alone {alone} m: the instances share state"
    assert da != db
