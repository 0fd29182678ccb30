"""absbench.run: the same summary and trace as `absbench run`, from a path, TOML text or a dict."""

import json
import math
import subprocess
import sys

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import pytest

import absbench

FIG14 = "scenarios/paper/fig14-dry-wet.toml"
SMALL = """schema_version = 2
name = "small"
initial_speed_mps = 20.0
duration_s = 3.0
seed = 3
[controller]
kind = "paper-fuzzy"
[[surface]]
from_s = 0.0
road = "wet-asphalt"
"""


def metrics(summary):
    """The summary without the keys that name where the scenario came from."""
    return {k: v for k, v in summary.items() if k != "warnings"}


def test_run_from_a_path_matches_the_cli_summary_and_trace(root, cli, tmp_path):
    path = root / FIG14
    summary, trace = absbench.run(path)
    out = tmp_path / "out"
    subprocess.run(
        [cli, "run", str(path), "--out", str(out), "--no-plots", "--format", "parquet"],
        check=True,
        capture_output=True,
    )
    expected = json.loads((out / "summary.json").read_text())
    assert summary == expected
    assert summary["status"] == "completed"
    cli_trace = pq.read_table(out / "trace.parquet")
    assert trace.column_names == cli_trace.column_names
    assert trace.num_rows == cli_trace.num_rows > 1000
    for name in trace.column_names:
        a = trace.column(name).to_numpy()
        b = cli_trace.column(name).to_numpy()
        assert np.array_equal(a, b, equal_nan=True), name


def test_a_run_without_standstill_warns_as_the_cli_does(tmp_path, cli):
    path = tmp_path / "short.toml"
    path.write_text(SMALL.replace("duration_s = ", "duration_s = 0.4 #"))
    summary, _ = absbench.run(path, trace=False)
    out = tmp_path / "out"
    subprocess.run(
        [cli, "run", str(path), "--out", str(out), "--no-plots"],
        check=True,
        capture_output=True,
    )
    expected = json.loads((out / "summary.json").read_text())
    assert any(w.startswith("no standstill") for w in summary["warnings"]), summary["warnings"]
    assert summary["warnings"] == expected["warnings"]


def test_the_trace_is_a_float64_table_with_the_trace_columns():
    summary, trace = absbench.run(SMALL)
    assert isinstance(trace, pa.Table)
    assert trace.column_names == absbench.trace_columns()
    assert trace.column_names[0] == "t_s"
    assert all(f.type == pa.float64() for f in trace.schema)
    t = trace.column("t_s").to_numpy()
    assert t[0] == 0.0 and np.all(np.diff(t) > 0)
    assert math.isclose(t[-1], summary["simulated_time_s"])
    df = trace.to_pandas()
    assert list(df.columns) == trace.column_names
    assert len(df) == trace.num_rows
    assert df["belt_speed_mps"].iloc[0] == pytest.approx(20.0)


def test_toml_text_path_and_dict_give_the_same_run(root, tmp_path):
    f = tmp_path / "small.toml"
    f.write_text(SMALL)
    from_path = absbench.run(f)
    from_text = absbench.run(SMALL)
    assert metrics(from_path[0]) == metrics(from_text[0])
    assert from_path[1].equals(from_text[1])
    if sys.version_info >= (3, 11):
        import tomllib

        from_dict = absbench.run(tomllib.loads(SMALL))
        assert metrics(from_dict[0]) == metrics(from_path[0])
        assert from_dict[1].equals(from_path[1])


def test_a_dict_scenario_is_a_plain_python_dict():
    scenario = {
        "schema_version": 2,
        "name": "from-dict",
        "initial_speed_mps": 15.0,
        "duration_s": 2.0,
        "controller": {"kind": "bang-bang"},
        "surface": [{"from_s": 0.0, "road": "dry-asphalt"}],
    }
    summary, trace = absbench.run(scenario)
    assert summary["scenario"] == "from-dict"
    assert summary["controller"] == "bang-bang"
    assert summary["initial_speed_mps"] == pytest.approx(15.0)


def test_same_scenario_same_bits():
    a = absbench.run(SMALL)
    b = absbench.run(SMALL)
    assert a[0] == b[0]
    assert a[1].equals(b[1])


def cli_error(cli, *args):
    """The message `absbench` prints after `error: ` (exit code 2)."""
    p = subprocess.run([cli, *args], capture_output=True, text=True)
    assert p.returncode == 2, p.stderr
    line = [l for l in p.stderr.splitlines() if l.startswith("error: ")][0]
    return p.stderr[p.stderr.index(line) + len("error: "):].rstrip("\n")


def test_a_missing_file_raises_the_cli_message(cli, tmp_path):
    missing = tmp_path / "missing.toml"
    with pytest.raises(absbench.Error) as e:
        absbench.run(missing)
    assert str(e.value) == cli_error(cli, "run", str(missing), "--out", str(tmp_path / "o"))
    assert "missing.toml" in str(e.value)


def test_an_invalid_scenario_raises_the_cli_message_with_file_and_line(cli, tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text(SMALL.replace("duration_s = 3.0", 'duration_s = "long"').replace(
        'road = "wet-asphalt"', 'road = "lava"'))
    with pytest.raises(absbench.Error) as e:
        absbench.run(bad)
    msg = str(e.value)
    assert msg == cli_error(cli, "run", str(bad), "--out", str(tmp_path / "o"))
    assert f"{bad}:4:" in msg
    assert isinstance(e.value, ValueError)


def test_errors_in_text_and_dicts_name_the_string_or_dict_and_the_line():
    with pytest.raises(absbench.Error, match=r"^<string>:4:\d+: invalid type"):
        absbench.run(SMALL.replace("duration_s = 3.0", 'duration_s = "x"'))
    with pytest.raises(absbench.Error, match=r"<dict>"):
        absbench.run({"schema_version": 2, "name": "d", "no_such_key": 1})
    with pytest.raises(absbench.Error, match=r"<dict>.*TOML"):
        absbench.run({"schema_version": 2, "name": None})
    with pytest.raises(TypeError):
        absbench.run(42)
