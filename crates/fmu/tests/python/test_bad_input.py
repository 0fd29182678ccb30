"""Bad input through the FMI interface: a parameter out of range gives an error status and a
logged message and the host goes on; a missing .fis in the resources fails instantiation, naming
the file; NaN inputs give a finite command and the fault flag."""

import math
import shutil
import zipfile

import pytest
from fmpy.fmi1 import FMICallException

from conftest import STEP_S, VERSIONS
from fmu_unit import Unit

ERROR = 3  # fmi2Error / fmi3Error


def messages(unit):
    return " | ".join(m for _, _, m in unit.log)


@pytest.mark.parametrize("v", VERSIONS)
def test_bench_parameter_out_of_range_is_an_error_status_and_logged(fmus, v):
    u = Unit(fmus[("bench", "fig14", v)], "bench")
    try:
        u.instantiate()
        if not u.v3:
            u.fmu.setupExperiment(startTime=0.0)
        with pytest.raises(FMICallException) as e:
            u.set(["bench.dt_s"], [0.5])
        assert e.value.status == ERROR
        assert any(s == ERROR for s, _, _ in u.log), u.log
        assert "bench.dt_s" in messages(u) and "0.5" in messages(u), u.log
        # The host survives: the instance resets and runs.
        u.reset()
        u.initialize({"bench.brake_gain_nm_per_pa": 2e-4})
        for k in range(5):
            u.set(["pressure_cmd_pa"], [3e6])
            u.step(k * STEP_S, STEP_S)
        assert u.get1("pressure_caliper_pa") > 0.0
    finally:
        u.close()


@pytest.mark.parametrize("v", VERSIONS)
def test_controller_parameter_out_of_range_is_an_error_status_and_logged(fmus, v):
    """A negative rolling radius in the controller's model of the bench: refused when set (or,
    at the latest, when initialisation ends), with the parameter named in the log."""
    u = Unit(fmus[("controller", "paper-fuzzy", v)], "ctrl")
    name = "model.rolling_radius_m"
    try:
        assert u.vars[name].causality == "parameter"
        u.instantiate()
        if u.v3:
            u.fmu.enterInitializationMode(startTime=0.0)
        else:
            u.fmu.setupExperiment(startTime=0.0)
            u.fmu.enterInitializationMode()
        with pytest.raises(FMICallException) as e:
            u.set([name], [-0.28])
            u.fmu.exitInitializationMode()
        assert e.value.status == ERROR
        assert "rolling_radius_m" in messages(u), u.log
        # The host goes on: reset, and the instance initialises with its defaults.
        u.reset()
        u.initialize()
        u.step(0.0, STEP_S)
    finally:
        u.close()


def without(src, dst, member_suffix):
    """A copy of the FMU `src` without the members ending in `member_suffix`."""
    with zipfile.ZipFile(src) as zin, zipfile.ZipFile(dst, "w", zipfile.ZIP_DEFLATED) as zout:
        for item in zin.infolist():
            if not item.filename.endswith(member_suffix):
                zout.writestr(item, zin.read(item.filename))


@pytest.mark.parametrize("v", VERSIONS)
def test_a_missing_fis_fails_instantiation_naming_the_file(fmus, tmp_path, v):
    src = fmus[("controller", "paper-fuzzy", v)]
    names = zipfile.ZipFile(src).namelist()
    fis = [n for n in names if n.startswith("resources/") and n.endswith(".fis")]
    assert fis, names
    gone = fis[-1].split("/")[-1]
    broken = tmp_path / "broken.fmu"
    without(src, broken, "/" + gone)
    u = Unit(broken, "broken")
    try:
        with pytest.raises(Exception, match="instantiate"):
            u.instantiate()
        assert gone in messages(u), u.log
    finally:
        u.fmu.freeLibrary()
        shutil.rmtree(u.dir, ignore_errors=True)


@pytest.mark.parametrize("v", VERSIONS)
def test_nan_inputs_give_a_finite_command_and_the_fault_flag(fmus, v):
    u = Unit(fmus[("controller", "paper-fuzzy", v)], "ctrl")
    try:
        u.instantiate()
        u.initialize()
        inputs = u.names("input")
        healthy = {
            "wheel_omega_meas_rad_s": 27.2 / 0.28,
            "pressure_meas_pa": 0.0,
            "pressure_demand_pa": 5e6,
            "belt_speed_meas_mps": 27.2,
        }
        u.set(inputs, [healthy.get(n, 0.0) for n in inputs])
        u.step(0.0, STEP_S)
        assert u.get1("fault") == 0.0
        u.set(inputs, [math.nan] * len(inputs))
        u.step(STEP_S, STEP_S)
        cmd = u.get1("pressure_cmd_pa")
        assert math.isfinite(cmd), cmd
        assert u.get1("fault") != 0.0
    finally:
        u.close()


@pytest.mark.parametrize("v", VERSIONS)
def test_a_nan_command_into_the_bench_is_an_error_status(fmus, v):
    u = Unit(fmus[("bench", "fig14", v)], "bench")
    try:
        u.instantiate()
        u.initialize()
        with pytest.raises(FMICallException):
            u.set(["pressure_cmd_pa"], [math.nan])
        assert "pressure_cmd_pa" in messages(u), u.log
    finally:
        u.close()
