"""Co-simulation through fmpy's low-level API at 10 ms, in the order the runner uses (bench outputs →
controller → bench input → bench step), on the paper's Fig. 14 scenario: the stopping distance is
within 0.5 % of `absbench run`'s and the command trace is identical, sample for sample, to its
trace.csv at every control instant where the controller saw the same inputs."""

import math

import pytest

from conftest import KINDS, STEP_S, VERSIONS
from fmu_unit import Unit, cosimulate


def control_rows(trace):
    """{control step k: row} for the trace rows at the control instants t = k · 10 ms."""
    rows = {}
    for i, t in enumerate(trace["t_s"]):
        k = round(t / STEP_S)
        if abs(t - k * STEP_S) < 1e-9 and k not in rows:
            rows[k] = i
    return rows


def at_csv_precision(v):
    """`v` as trace.csv writes it: rounded to 9 significant digits."""
    return v if math.isnan(v) or math.isinf(v) else float(f"{v:.9g}")


def compare(samples, trace, csv=False):
    """Checks the samples against a trace of `absbench run`: bit for bit (the Parquet trace), or at
    trace.csv's 9 significant digits (`csv`). Returns how many control instants were compared;
    fails naming the first differing sample (time, both values)."""
    rows = control_rows(trace)
    same = at_csv_precision if csv else (lambda v: v)
    compared = 0
    for k, (t, inputs, cmd) in enumerate(samples):
        assert k in rows, f"t = {t} s: no row of the trace at this control instant"
        i = rows[k]
        for name, v in inputs.items():
            if name in trace and same(v) != trace[name][i] and not (
                math.isnan(v) and math.isnan(trace[name][i])
            ):
                raise AssertionError(
                    f"first differing input at t = {trace['t_s'][i]} s (control step {k}): "
                    f"{name} = {v!r} through the FMUs, {trace[name][i]!r} in absbench run"
                )
        want = trace["pressure_cmd_pa"][i]
        assert same(cmd) == want, (
            f"first differing command at t = {trace['t_s'][i]} s (control step {k}): "
            f"{cmd!r} Pa through the FMUs, {want!r} Pa in absbench run"
        )
        compared += 1
    return compared


def run_pair(fmus, kind, v):
    bench = Unit(fmus[("bench", "fig14", v)], "bench")
    ctrl = Unit(fmus[("controller", kind, v)], "controller")
    try:
        for u in (bench, ctrl):
            u.instantiate()
            u.initialize()
        samples = cosimulate(bench, ctrl, STEP_S, 10.0)
        distance = bench.get1("belt_distance_m")
        standstill = bench.get1("standstill")
    finally:
        bench.close()
        ctrl.close()
    return samples, distance, standstill


@pytest.mark.parametrize("v", VERSIONS)
def test_fig14_paper_fuzzy_matches_absbench_run(fmus, native_runs, exact_runs, v):
    summary, trace, _ = native_runs("paper-fuzzy")
    samples, distance, standstill = run_pair(fmus, "paper-fuzzy", v)
    assert standstill == 1.0
    want = summary["stopping_distance_m"]
    assert abs(distance - want) <= 0.005 * want, f"stopping distance {distance} m, absbench run {want} m"
    n = compare(samples, trace, csv=True)
    exact = exact_runs("paper-fuzzy")
    assert compare(samples, exact) == n
    # The whole stop was compared: every control instant of the native run (the last row is the
    # standstill, between two control instants, or a control instant after it).
    native_instants = len(control_rows(exact))
    assert n >= native_instants - 1, f"{n} control instants compared of {native_instants}"


@pytest.mark.parametrize("v", VERSIONS)
@pytest.mark.parametrize("kind", [k for k in KINDS if k != "paper-fuzzy"])
def test_fig14_every_kind_matches_absbench_run(fmus, native_runs, exact_runs, kind, v):
    summary, trace, _ = native_runs(kind)
    samples, distance, _ = run_pair(fmus, kind, v)
    want = summary["stopping_distance_m"]
    if want is not None:
        assert abs(distance - want) <= 0.005 * want, f"{kind}: {distance} m, absbench run {want} m"
    compare(samples, trace, csv=True)
    compare(samples, exact_runs(kind))


def test_a_difference_is_named(native_runs):
    """The comparison fails, naming the first differing sample, when a command differs."""
    _, trace, _ = native_runs("paper-fuzzy")
    rows = control_rows(trace)
    samples = [(k * STEP_S, {}, trace["pressure_cmd_pa"][rows[k]]) for k in range(50)]
    t, inputs, cmd = samples[30]
    samples[30] = (t, inputs, cmd + 1.0)
    with pytest.raises(AssertionError, match=r"first differing command at t = 0\.3 s \(control step 30\)"):
        compare(samples, trace, csv=True)
