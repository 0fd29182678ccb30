"""Attacks on an FMU through fmpy, one per process: `python attack_cases.py CASE FMU [DIR]`.

Each case drives the FMU wrongly and checks that the library answers with an error status and a
logged message (or the documented behaviour). It prints `OK` and exits 0 when the FMU behaved;
an assertion exits 1; a crash of the host (a signal) is seen by the parent test
(test_attacks.py) as a negative return code.
"""

from __future__ import annotations

import math
import sys

from fmpy.fmi1 import FMICallException

from fmu_unit import Unit

ERROR = 3
STEP_S = 0.01


def messages(u):
    return " | ".join(m for _, _, m in u.log)


def expect_error(u, what, call, *, logged=None):
    """`call()` must raise an fmpy call exception with fmiError, and a message be logged."""
    n = len(u.log)
    try:
        call()
    except FMICallException as e:
        assert e.status == ERROR, f"{what}: status {e.status}"
    else:
        raise AssertionError(f"{what}: accepted")
    new = [m for s, _, m in u.log[n:] if s == ERROR]
    assert new, f"{what}: no error message logged ({u.log[n:]})"
    if logged is not None:
        assert logged in " | ".join(new), f"{what}: {logged!r} not in {new}"


def begin(u):
    if u.v3:
        u.fmu.enterInitializationMode(startTime=0.0)
    else:
        u.fmu.setupExperiment(startTime=0.0)
        u.fmu.enterInitializationMode()


def params(u):
    return [v for v in u.md.modelVariables if v.causality == "parameter"]


def a_real_var(u):
    for v in u.md.modelVariables:
        if v.causality == "input" and u._kind(v.name) == "real":
            return v
    raise AssertionError("no Real input")


# -- the cases -------------------------------------------------------------------------------


def case_param_after_init(u):
    u.instantiate()
    u.initialize()
    p = params(u)[0]
    expect_error(u, "a parameter set in step mode", lambda: u.set([p.name], [p.start]), logged=p.name)
    u.step(0.0, STEP_S)  # still usable


def case_param_bad_values(u):
    """Every parameter, each of NaN, ±inf, ±1e300 (Real), huge and negative (Integer), before
    the end of initialisation: an error status with a message, or accepted; initialisation
    then either succeeds (and the unit steps) or fails with a message. Never a crash."""
    real_bad = [math.nan, math.inf, -math.inf, 1e300, -1e300, -1.0, 0.0]
    int_bad = [-(2**31), 2**31 - 1, -1, 0]
    for p in params(u):
        kind = u._kind(p.name)
        values = real_bad if kind == "real" else int_bad if kind == "int" else [True, False]
        for x in values:
            u.instantiate()
            begin(u)
            n = len(u.log)
            try:
                u.set([p.name], [x])
                accepted = True
            except FMICallException as e:
                assert e.status == ERROR, (p.name, x, e.status)
                assert any(s == ERROR and p.name in m for s, _, m in u.log[n:]), (p.name, x, u.log[n:])
                accepted = False
            if accepted and kind == "real":
                assert math.isfinite(x), f"{p.name} = {x} accepted"
            try:
                u.fmu.exitInitializationMode()
                for k in range(3):
                    u.step(k * STEP_S, STEP_S)
            except FMICallException as e:
                assert e.status == ERROR, (p.name, x, e.status)
                assert any(s == ERROR for s, _, _ in u.log[n:]), (p.name, x, u.log[n:])
            u.fmu.terminate()
            u.free_instance()


def case_int_bool_on_real(u):
    u.instantiate()
    begin(u)
    v = a_real_var(u)
    vr = [v.valueReference]
    if u.v3:
        expect_error(u, "setInt32 on a Float64", lambda: u.fmu.setInt32(vr, [1]), logged=v.name)
    else:
        expect_error(u, "setInteger on a Real", lambda: u.fmu.setInteger(vr, [1]), logged=v.name)
    expect_error(u, "setBoolean on a Real", lambda: u.fmu.setBoolean(vr, [True]), logged=v.name)
    if u.v3:
        expect_error(u, "getInt32 on a Float64", lambda: u.fmu.getInt32(vr), logged=v.name)
    else:
        expect_error(u, "getInteger on a Real", lambda: u.fmu.getInteger(vr), logged=v.name)
    expect_error(u, "getBoolean on a Real", lambda: u.fmu.getBoolean(vr), logged=v.name)
    # And the reverse: a Real written into an Integer or a Boolean parameter, a Boolean into an
    # Integer one.
    set_real = u.fmu.setFloat64 if u.v3 else u.fmu.setReal
    for p in params(u):
        kind = u._kind(p.name)
        if kind == "real":
            continue
        pvr = [p.valueReference]
        expect_error(u, f"setReal on {p.name}", lambda: set_real(pvr, [1.5]), logged=p.name)
        if kind == "int":
            expect_error(u, f"setBoolean on {p.name}", lambda: u.fmu.setBoolean(pvr, [True]), logged=p.name)


def case_step_errors(u):
    u.instantiate()
    expect_error(u, "doStep before initialisation", lambda: u.step(0.0, STEP_S))
    u.initialize()
    expect_error(u, "doStep of a wrong size", lambda: u.step(0.0, 0.003))
    expect_error(u, "doStep of a negative size", lambda: u.step(0.0, -STEP_S))
    expect_error(u, "doStep of a NaN size", lambda: u.step(0.0, math.nan))
    expect_error(u, "doStep from a wrong time", lambda: u.step(0.5, STEP_S))
    expect_error(u, "doStep from an infinite time", lambda: u.step(math.inf, STEP_S))
    u.step(0.0, STEP_S)
    expect_error(u, "doStep repeating a time", lambda: u.step(0.0, STEP_S))
    u.step(STEP_S, STEP_S)


def case_unknown_vr(u):
    u.instantiate()
    u.initialize()
    bad = [10_000, 2**32 - 1]
    if u.v3:
        expect_error(u, "getFloat64 of an unknown reference", lambda: u.fmu.getFloat64(bad))
        expect_error(u, "setFloat64 of an unknown reference", lambda: u.fmu.setFloat64(bad, [1.0, 1.0]))
        expect_error(u, "getInt32 of an unknown reference", lambda: u.fmu.getInt32(bad))
    else:
        expect_error(u, "getReal of an unknown reference", lambda: u.fmu.getReal(bad))
        expect_error(u, "setReal of an unknown reference", lambda: u.fmu.setReal(bad, [1.0, 1.0]))
        expect_error(u, "getInteger of an unknown reference", lambda: u.fmu.getInteger(bad))
    expect_error(u, "getBoolean of an unknown reference", lambda: u.fmu.getBoolean(bad))


def case_terminate_twice_and_free_null(u):
    u.instantiate()
    u.initialize()
    u.step(0.0, STEP_S)
    u.fmu.terminate()
    u.fmu.terminate()  # accepted in every state (documented)
    expect_error(u, "doStep after terminate", lambda: u.step(STEP_S, STEP_S))
    u.reset()
    u.initialize()
    u.step(0.0, STEP_S)
    u.fmu.terminate()
    u.free_instance()
    # freeInstance(NULL) is allowed by the standard and does nothing.
    free = u.fmu.fmi3FreeInstance if u.v3 else u.fmu.fmi2FreeInstance
    free(None)
    free(None)


def case_nonfinite_inputs(u):
    """Controller: NaN and ±inf in every input give a finite command and a fault flag. Bench: a
    non-finite command is refused with a message."""
    u.instantiate()
    u.initialize()
    inputs = u.names("input")
    t = 0.0
    if "pressure_cmd_pa" in inputs:
        for x in (math.nan, math.inf, -math.inf):
            expect_error(u, f"command {x}", lambda: u.set(["pressure_cmd_pa"], [x]), logged="pressure_cmd_pa")
        u.set(["pressure_cmd_pa"], [1e30])  # finite but absurd: the amplifier clamps it
        u.step(t, STEP_S)
        for name in u.names("output"):
            assert math.isfinite(u.get1(name)), name
        return
    healthy = {
        "wheel_omega_meas_rad_s": 27.2 / 0.28,
        "wheel_omega_rad_s": 27.2 / 0.28,
        "pressure_demand_pa": 5e6,
        "belt_speed_meas_mps": 27.2,
        "belt_speed_mps": 27.2,
        "slip_peak": 0.17,
        "mu_peak": 1.1,
    }
    for bad_name in inputs:
        for x in (math.nan, math.inf, -math.inf):
            vals = [x if n == bad_name else healthy.get(n, 0.0) for n in inputs]
            u.set(inputs, vals)
            u.step(t, STEP_S)
            t += STEP_S
            cmd = u.get1("pressure_cmd_pa")
            assert math.isfinite(cmd), (bad_name, x, cmd)
            assert 0.0 <= cmd <= 5e6 + 1.0, (bad_name, x, cmd)
    u.set(inputs, [math.nan] * len(inputs))
    u.step(t, STEP_S)
    assert u.get1("fault") != 0.0


def case_instantiate_fails(u, needle):
    """A tampered FMU: instantiation fails, and the log names `needle`."""
    try:
        u.instantiate()
    except Exception:
        pass
    else:
        raise AssertionError(f"instantiated; log: {u.log}")
    assert any(needle in m for _, _, m in u.log), (needle, u.log)


CASES = {
    "param_after_init": case_param_after_init,
    "param_bad_values": case_param_bad_values,
    "int_bool_on_real": case_int_bool_on_real,
    "step_errors": case_step_errors,
    "unknown_vr": case_unknown_vr,
    "terminate_twice": case_terminate_twice_and_free_null,
    "nonfinite_inputs": case_nonfinite_inputs,
}


def main():
    case, path = sys.argv[1], sys.argv[2]
    u = Unit(path, "attacked")
    try:
        if case == "instantiate_fails":
            case_instantiate_fails(u, sys.argv[3])
        else:
            CASES[case](u)
    finally:
        if u.fmu.component is not None:
            try:
                u.fmu.terminate()
            except FMICallException:
                pass
        u.close()
    print("OK")


if __name__ == "__main__":
    main()
