"""A thin driver over fmpy's low-level API (FMU2Slave / FMU3Slave) for the FMU tests.

One `Unit` is one FMU: extracted once, its library loaded once; `instantiate()` makes an
instance, with every log message the FMU sends kept in `unit.log` (status, category, message).
"""

from __future__ import annotations

import ctypes
import shutil
import tempfile

from fmpy import extract, read_model_description
from fmpy.fmi2 import (
    FMU2Slave,
    fmi2CallbackAllocateMemoryTYPE,
    fmi2CallbackFreeMemoryTYPE,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
)
from fmpy.fmi3 import FMU3Slave
from fmpy import calloc, free


class Unit:
    """One FMU (FMI 2.0 or 3.0 Co-Simulation) driven through fmpy's low-level API."""

    def __init__(self, path, name="unit", unzip_dir=None):
        self.path = str(path)
        self.md = read_model_description(self.path)
        self.v3 = self.md.fmiVersion.startswith("3")
        self._own_dir = unzip_dir is None
        self.dir = extract(self.path) if unzip_dir is None else str(unzip_dir)
        self.vars = {v.name: v for v in self.md.modelVariables}
        cls = FMU3Slave if self.v3 else FMU2Slave
        self.fmu = cls(
            guid=self.md.guid,
            unzipDirectory=self.dir,
            modelIdentifier=self.md.coSimulation.modelIdentifier,
            instanceName=name,
        )
        self.log = []
        self._callbacks = None

    # -- the variables ---------------------------------------------------------------------

    def names(self, causality):
        return [v.name for v in self.md.modelVariables if v.causality == causality]

    def _kind(self, name):
        t = self.vars[name].type
        if t in ("Real", "Float64"):
            return "real"
        if t in ("Integer", "Int32"):
            return "int"
        if t == "Boolean":
            return "bool"
        raise ValueError(f"{name}: type {t} not handled")

    def get(self, names):
        """The values of `names`, as floats, in order."""
        out = {}
        by_kind = {}
        for n in names:
            by_kind.setdefault(self._kind(n), []).append(n)
        for kind, ns in by_kind.items():
            vrs = [self.vars[n].valueReference for n in ns]
            if kind == "real":
                vals = self.fmu.getFloat64(vrs) if self.v3 else self.fmu.getReal(vrs)
            elif kind == "int":
                vals = self.fmu.getInt32(vrs) if self.v3 else self.fmu.getInteger(vrs)
            else:
                vals = self.fmu.getBoolean(vrs)
            out.update(zip(ns, (float(v) for v in vals)))
        return [out[n] for n in names]

    def get1(self, name):
        return self.get([name])[0]

    def set(self, names, values):
        for n, v in zip(names, values):
            vr = [self.vars[n].valueReference]
            kind = self._kind(n)
            if kind == "real":
                (self.fmu.setFloat64 if self.v3 else self.fmu.setReal)(vr, [float(v)])
            elif kind == "int":
                (self.fmu.setInt32 if self.v3 else self.fmu.setInteger)(vr, [int(v)])
            else:
                self.fmu.setBoolean(vr, [bool(v)])

    # -- the lifecycle ---------------------------------------------------------------------

    def instantiate(self):
        """Makes an instance; log messages go to `self.log`."""

        def keep(status, category, message):
            dec = lambda s: s.decode("utf-8", "replace") if isinstance(s, bytes) else str(s)
            self.log.append((int(status), dec(category), dec(message)))

        if self.v3:

            def log3(env, status, category, message):
                keep(status, category, message)

            self.fmu.instantiate(logMessage=log3, loggingOn=True)
        else:

            def log2(env, instance, status, category, message):
                keep(status, category, message)

            cb = fmi2CallbackFunctions()
            cb.logger = fmi2CallbackLoggerTYPE(log2)
            cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
            cb.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
            try:
                from fmpy.logging import addLoggerProxy

                addLoggerProxy(ctypes.byref(cb))
            except Exception:  # fmpy without its logging proxy: messages come unformatted
                pass
            self._callbacks = cb
            self.fmu.instantiate(callbacks=cb, loggingOn=True)

    def initialize(self, params=None):
        """Enters and leaves initialisation at t = 0, setting `params` (name → value) between."""
        if self.v3:
            self.fmu.enterInitializationMode(startTime=0.0)
        else:
            self.fmu.setupExperiment(startTime=0.0)
            self.fmu.enterInitializationMode()
        if params:
            self.set(list(params), list(params.values()))
        self.fmu.exitInitializationMode()

    def step(self, t, h):
        self.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)

    def reset(self):
        self.fmu.reset()

    def free_instance(self):
        """Frees the instance but keeps the library loaded (for many instances in a row)."""
        if self.v3:
            self.fmu.fmi3FreeInstance(self.fmu.component)
        else:
            self.fmu.fmi2FreeInstance(self.fmu.component)
        self.fmu.component = None

    def close(self):
        """Terminates and frees the instance, unloads the library, removes the extracted files."""
        try:
            if self.fmu.component is not None:
                self.fmu.terminate()
                self.fmu.freeInstance()
            else:
                self.fmu.freeLibrary()
        finally:
            if self._own_dir:
                shutil.rmtree(self.dir, ignore_errors=True)


def cosimulate(bench, ctrl, step_s, t_end_s):
    """The co-simulation in the contract's order, per step: the bench's outputs → the controller's
    inputs (coupled by name) → controller.doStep → the command → the bench's input →
    bench.doStep. Stops after the step where the bench reports standstill.

    Returns a list of samples: (t, {controller input: value}, command, bench outputs after).
    """
    inputs = ctrl.names("input")
    outputs = set(bench.names("output"))
    missing = [n for n in inputs if n not in outputs]
    assert not missing, f"controller inputs without a bench output of the same name: {missing}"
    samples = []
    n = int(round(t_end_s / step_s))
    for k in range(n):
        t = k * step_s
        if bench.get1("standstill") != 0.0:
            break
        vals = bench.get(inputs)
        ctrl.set(inputs, vals)
        ctrl.step(t, step_s)
        cmd = ctrl.get1("pressure_cmd_pa")
        bench.set(["pressure_cmd_pa"], [cmd])
        bench.step(t, step_s)
        samples.append((t, dict(zip(inputs, vals)), cmd))
    return samples
