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

__all__ = ["Error", "Fis", "SweepSpec", "run", "scenario_source", "sweep", "trace_columns"]

Scenario = Union[str, "os.PathLike[str]", Mapping[str, Any]]


def scenario_source(scenario: Scenario, path=None) -> Tuple[str, str, str]:
    """How the native layer reads ``scenario``: ``(kind, source, label)``.

    - an ``os.PathLike`` (``pathlib.Path``) is a file;
    - a ``str`` holding a newline or ``=`` is TOML text, any other ``str`` a path;
    - a mapping (``dict``) is a document as TOML tables would load it.

    For the two in-memory forms, ``path`` is the file name that messages give and whose folder
    relative paths inside (``.fis`` files, curves, a sweep's base scenario) are taken from;
    default ``<string>`` or ``<dict>`` in the current folder.
    """
    if isinstance(scenario, os.PathLike):
        return ("path", os.fspath(scenario), os.fspath(scenario))
    if isinstance(scenario, str):
        if "\n" in scenario or "=" in scenario:
            return ("toml", scenario, os.fspath(path) if path is not None else "<string>")
        return ("path", scenario, scenario)
    if isinstance(scenario, Mapping):
        label = os.fspath(path) if path is not None else "<dict>"
        try:
            text = json.dumps(scenario, allow_nan=False)
        except (TypeError, ValueError) as e:
            raise Error(f"{label}: the document cannot be written as TOML: {e}") from None
        return ("json", text, label)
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


def run(scenario: Scenario, *, path=None, trace: bool = True) -> Tuple[dict, "pa.Table | None"]:
    """Runs one scenario in memory; returns ``(summary, trace)``.

    ``scenario`` is a path, the TOML text of a scenario or a dict (see :func:`scenario_source`,
    which also says what ``path`` does). With ``trace=False`` the trace is not handed over
    (``None``), which saves copying it when only the summary is wanted.

    ``summary`` is the dict that ``summary.json`` of ``absbench sim run`` holds (``status``,
    ``reason`` and ``at_s`` when the run failed, ``warnings``, then every metric). ``trace`` is a
    ``pyarrow.Table`` with one ``float64`` column per trace channel, in SI units (the same
    columns as ``trace.csv``); ``trace.to_pandas()`` gives a DataFrame.

    A run that fails on the way (a non-finite value) is not an exception: its summary says
    ``status == "failed"`` with the ``reason``, and the trace holds the rows up to it.
    Raises :class:`Error` for a scenario that cannot be read or is invalid.
    """
    kind, source, label = scenario_source(scenario, path)
    summary_json, names, columns, rows = _native.run(kind, source, label, trace)
    return json.loads(summary_json), (_table(names, columns, rows) if trace else None)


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
        data = np.ascontiguousarray(a, dtype=np.float64).tobytes()
        out = np.frombuffer(self._fis.eval_bytes(data, rows), dtype=np.float64)
        return out.reshape(batch + (len(self._fis.outputs),))

    def __call__(self, x) -> np.ndarray:
        return self.eval(x)

    def __repr__(self) -> str:
        return repr(self._fis)


_ARROW_TYPES = {"bool": pa.bool_(), "int": pa.int64(), "float": pa.float64(), "str": pa.string()}


class SweepSpec:
    """A sweep spec (path, TOML text or dict): the base scenario, the axes and the sampling.

    Parsing checks every axis against the base scenario, so a bad key or value raises
    :class:`Error` here, naming the axis and the key, before any run.
    """

    def __init__(self, spec, *, path=None):
        if isinstance(spec, Mapping):
            _, js, label = scenario_source(spec, path)
            kind, source = "toml", _native.json_to_toml(js, label)
        else:
            kind, source, label = scenario_source(spec, path)
        self._sweep = _native.Sweep(kind, source, label)
        self._schema = pa.schema(
            [
                pa.field(n, _ARROW_TYPES[k], nullable=(n != "run_index"))
                for n, k in self._sweep.columns
            ]
        )

    name = property(lambda self: self._sweep.name, doc="The spec's name.")
    runs = property(lambda self: self._sweep.runs, doc="Runs of the whole sweep.")
    axes = property(lambda self: list(self._sweep.axes), doc="The axes' dotted paths.")
    scenario_path = property(lambda self: self._sweep.scenario_path, doc="The base scenario.")
    schema = property(lambda self: self._schema, doc="The runs table's pyarrow schema.")

    def params(self, run_index: int) -> dict:
        """Run ``run_index``'s axis values, ``{axis path: value}``."""
        return dict(zip(self.axes, self._sweep.params(run_index)))

    def scenario(self, run_index: int) -> str:
        """The TOML text of run ``run_index``'s scenario (run it with
        ``absbench.run(text, path=spec.scenario_path)``); raises :class:`Error` when that
        scenario is invalid (its row is then ``spec.row(run_index)``)."""
        return self._sweep.scenario(run_index)

    def row(self, run_index: int, summary: Union[dict, None] = None) -> dict:
        """The runs-table row of run ``run_index`` from the summary that :func:`run` gave for
        its scenario (``None``: the scenario was invalid): the row ``absbench sweep run``
        writes, as ``{column: value}``."""
        return dict(zip(self._schema.names, self._sweep.row(run_index, summary)))

    def table(self, rows) -> pa.Table:
        """A runs table (this spec's schema) from rows made by :meth:`row`."""
        return pa.Table.from_pylist(list(rows), schema=self._schema)

    def run_rows(self, run_indices) -> pa.Table:
        """Runs the given runs in this thread (in Rust, one after the other); their rows."""
        cols = self._sweep.run_rows([int(i) for i in run_indices])
        return self._columns_table(cols)

    def run(self, *, shard=None, threads=None, confirm_large=False) -> pa.Table:
        """Runs the sweep, or shard ``(I, N)`` of it, on all cores; the runs table."""
        if isinstance(shard, str):
            i, _, n = shard.partition("/")
            shard = (int(i), int(n))
        cols = self._sweep.run(shard, threads, confirm_large)
        return self._columns_table(cols)

    def _columns_table(self, cols) -> pa.Table:
        arrays = [pa.array(c, type=f.type) for c, f in zip(cols, self._schema)]
        return pa.Table.from_arrays(arrays, schema=self._schema)

    def __repr__(self) -> str:
        return repr(self._sweep)


def sweep(spec, *, path=None, shard=None, threads=None, confirm_large=False) -> pa.Table:
    """Runs a sweep spec (path, TOML text or dict) on all cores and returns the runs table: one
    row per run with ``run_index``, the axis values, ``status``, ``error`` and every summary
    metric; the same rows as ``absbench sweep run`` writes to ``runs/``.

    ``shard="I/N"`` (or ``(I, N)``) runs only the runs whose index mod N is I − 1. A spec of more
    than 10⁶ runs needs ``confirm_large=True``. Raises :class:`Error` for a bad spec.
    """
    return SweepSpec(spec, path=path).run(shard=shard, threads=threads, confirm_large=confirm_large)
