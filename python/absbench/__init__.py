"""absbench from Python: run scenarios and sweeps, evaluate fuzzy systems, all in memory.

>>> import absbench
>>> summary, trace = absbench.run("scenarios/paper/dry-asphalt.toml")
>>> summary["status"], summary["stopping_distance_m"]
>>> df = trace.to_pandas()

Errors of bad input raise :class:`absbench.Error` (a ``ValueError``) carrying the message the
``absbench`` command prints: the file, the line and what is wrong.
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any, Mapping, Tuple, Union

import numpy as np
import pyarrow as pa

from . import _native
from ._native import Error

__all__ = ["Error", "Fis", "run", "scenario_source", "trace_columns", "sweep"]

Scenario = Union[str, "os.PathLike[str]", Mapping[str, Any]]


def scenario_source(scenario: Scenario, base_dir: Union[str, "os.PathLike[str]", None] = None) -> Tuple[str, str, str]:
    """How the native layer reads ``scenario``: ``(kind, source, label)``.

    - an ``os.PathLike`` (``pathlib.Path``) is a file;
    - a ``str`` holding a newline or ``=`` is the TOML text of a scenario, any other ``str`` a path;
    - a mapping (``dict``) is a scenario as TOML tables would load it.

    For the two in-memory forms, messages name the scenario ``<string>`` or ``<dict>``, and
    relative paths inside it (``.fis`` files, curves) are taken from ``base_dir`` (default: the
    current directory).
    """
    base = Path(base_dir) if base_dir is not None else Path()
    if isinstance(scenario, os.PathLike):
        return ("path", os.fspath(scenario), os.fspath(scenario))
    if isinstance(scenario, str):
        if "\n" in scenario or "=" in scenario:
            return ("toml", scenario, str(base / "<string>"))
        return ("path", scenario, scenario)
    if isinstance(scenario, Mapping):
        try:
            text = json.dumps(scenario, allow_nan=False)
        except (TypeError, ValueError) as e:
            raise Error(f"<dict>: the scenario cannot be written as TOML: {e}") from None
        return ("json", text, str(base / "<dict>"))
    raise TypeError(
        "scenario must be a path, the TOML text of a scenario or a dict, "
        f"not {type(scenario).__name__}"
    )


def _table(names, data, rows) -> pa.Table:
    """The trace as a pyarrow Table whose columns are slices of the bytes made by Rust (no copy)."""
    buf = pa.py_buffer(data)
    width = rows * 8
    arrays = [
        pa.Array.from_buffers(pa.float64(), rows, [None, buf.slice(i * width, width)])
        for i in range(len(names))
    ]
    return pa.Table.from_arrays(arrays, names=list(names))


def run(scenario: Scenario, *, base_dir=None) -> Tuple[dict, pa.Table]:
    """Runs one scenario in memory; returns ``(summary, trace)``.

    ``summary`` is the dict that ``summary.json`` of ``absbench sim run`` holds (``status``,
    ``reason`` and ``at_s`` when the run failed, ``warnings``, then every metric). ``trace`` is a
    ``pyarrow.Table`` with one ``float64`` column per trace channel, in SI units (the same
    columns as ``trace.csv``); ``trace.to_pandas()`` gives a DataFrame.

    A run that fails on the way (a non-finite value) is not an exception: its summary says
    ``status == "failed"`` with the ``reason``, and the trace holds the rows up to it.
    Raises :class:`Error` for a scenario that cannot be read or is invalid.
    """
    kind, source, label = scenario_source(scenario, base_dir)
    summary_json, names, data, rows = _native.run(kind, source, label)
    return json.loads(summary_json), _table(names, data, rows)


def trace_columns() -> list:
    """The trace's column names, in order."""
    return list(_native.trace_columns())


class Fis:
    """A fuzzy inference system read from a MATLAB ``.fis`` file.

    ``Fis(path).eval(x)`` evaluates it over a NumPy array ``x`` whose last axis holds the inputs
    (``x.shape[-1] == len(fis.inputs)``; a system of one input also takes any array of values).
    The result has the shape of ``x`` without its last axis, plus one axis of ``len(fis.outputs)``
    outputs: ``(n, inputs) → (n, outputs)``, ``(inputs,) → (outputs,)``.
    """

    def __init__(self, path: Union[str, "os.PathLike[str]"], points: Union[int, None] = None):
        self._fis = _native.Fis(os.fspath(path), points)

    name = property(lambda self: self._fis.name, doc="The system's name.")
    path = property(lambda self: self._fis.path, doc="The file it was read from.")
    inputs = property(lambda self: list(self._fis.inputs), doc="Input names.")
    outputs = property(lambda self: list(self._fis.outputs), doc="Output names.")
    input_ranges = property(lambda self: list(self._fis.input_ranges), doc="Input ranges.")
    output_ranges = property(lambda self: list(self._fis.output_ranges), doc="Output ranges.")
    points = property(lambda self: self._fis.points, doc="Mamdani output samples.")

    def eval(self, x) -> np.ndarray:
        """Evaluates the system at every point of ``x`` (see the class docs for shapes)."""
        a = np.asarray(x, dtype=np.float64)
        n_in = len(self._fis.inputs)
        if n_in == 1 and (a.ndim == 0 or a.shape[-1] != 1):
            a = a[..., np.newaxis]
        if a.ndim == 0 or a.shape[-1] != n_in:
            raise ValueError(
                f"{self._fis.path}: the system has {n_in} inputs "
                f"({', '.join(self._fis.inputs)}); the array's last axis must hold them, "
                f"got shape {a.shape}"
            )
        batch = a.shape[:-1]
        rows = int(np.prod(batch, dtype=np.int64))
        data = np.ascontiguousarray(a, dtype="<f8").tobytes()
        out = np.frombuffer(self._fis.eval_bytes(data, rows), dtype="<f8")
        return out.reshape(batch + (len(self._fis.outputs),))

    def __call__(self, x) -> np.ndarray:
        return self.eval(x)

    def __repr__(self) -> str:
        return repr(self._fis)


def sweep(spec, **kwargs):
    """Runs a sweep spec in memory; returns the runs table (see :mod:`absbench.sweep`)."""
    from ._sweep import sweep as _sweep

    return _sweep(spec, **kwargs)
