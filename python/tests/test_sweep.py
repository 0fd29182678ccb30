"""absbench.sweep and SweepSpec: the same rows as `absbench sweep run`, shards, and bad specs."""

import subprocess

import pyarrow as pa
import pyarrow.parquet as pq
import pytest

import absbench

SPEC = """name = "py-small"
scenario = "{base}"
seed = 11

[[axis]]
path = "controller.kind"
values = ["paper-fuzzy", "pi"]

[[axis]]
path = "initial_speed_mps"
from = 12.0
to = 20.0
step = 4.0

[[axis]]
path = "surface[1].from_s"
draws = 2
distribution = "log-uniform"
low = 0.5
high = 2.0

[kind.pi]
slip_ref = 0.12
"""


@pytest.fixture(scope="module")
def spec_file(root, tmp_path_factory):
    d = tmp_path_factory.mktemp("spec")
    f = d / "small.toml"
    f.write_text(SPEC.format(base=root / "scenarios/sweeps/base-mu-jump.toml"))
    return f


def cli_rows(cli, spec, out, *extra):
    """The rows `absbench sweep run` writes, in run-index order."""
    subprocess.run(
        [cli, "sweep", "run", str(spec), "--out", str(out), "--quiet", *extra],
        check=True,
        capture_output=True,
    )
    parts = sorted((out / "runs").glob("*.parquet"))
    assert parts
    t = pa.concat_tables([pq.read_table(p) for p in parts])
    return sorted(t.to_pylist(), key=lambda r: r["run_index"])


@pytest.fixture(scope="module")
def expected(cli, spec_file, tmp_path_factory):
    return cli_rows(cli, spec_file, tmp_path_factory.mktemp("cli") / "out")


def test_sweep_gives_the_rows_of_the_cli(spec_file, expected):
    table = absbench.sweep(spec_file)
    assert isinstance(table, pa.Table)
    assert table.num_rows == 2 * 3 * 2 == len(expected)
    assert table.column_names[:5] == [
        "run_index", "controller.kind", "initial_speed_mps", "surface[1].from_s", "status"]
    assert table.to_pylist() == expected
    assert set(table.column("status").to_pylist()) == {"completed"}
    df = table.to_pandas()
    assert list(df["run_index"]) == list(range(12))


def test_spec_rows_from_absbench_run_equal_the_sweep_rows(spec_file, expected):
    spec = absbench.SweepSpec(spec_file)
    assert spec.runs == 12
    for i in (0, 7, 11):
        summary, trace = absbench.run(spec.scenario(i), path=spec.scenario_path, trace=False)
        assert trace is None
        assert spec.row(i, summary) == expected[i]
        assert spec.params(i) == {a: expected[i][a] for a in spec.axes}
    assert spec.run_rows([3, 5]).to_pylist() == [expected[3], expected[5]]
    with pytest.raises(IndexError, match="12 runs"):
        spec.row(12)


def test_a_shard_gives_the_same_rows_as_the_unsharded_sweep(spec_file, expected):
    rows = absbench.sweep(spec_file, shard="2/3").to_pylist()
    assert rows == [r for r in expected if r["run_index"] % 3 == 1]
    assert absbench.sweep(spec_file, shard=(1, 1), threads=1).to_pylist() == expected


def test_a_spec_as_text_or_dict(root, spec_file, expected):
    text = spec_file.read_text()
    assert absbench.sweep(text, path=spec_file).to_pylist() == expected
    import sys

    if sys.version_info >= (3, 11):
        import tomllib

        d = tomllib.loads(text)
        assert absbench.sweep(d, path=spec_file).to_pylist() == expected


def cli_error(cli, spec, tmp_path):
    p = subprocess.run(
        [cli, "sweep", "run", str(spec), "--out", str(tmp_path / "o"), "--quiet"],
        capture_output=True, text=True)
    assert p.returncode == 2, p.stderr
    return p.stderr.split("error: ", 1)[1].rstrip("\n")


def test_an_unknown_key_is_an_error_naming_the_axis_and_key_as_the_cli_does(cli, spec_file, tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text(spec_file.read_text().replace('path = "initial_speed_mps"', 'path = "initial_sped_mps"'))
    with pytest.raises(absbench.Error) as e:
        absbench.SweepSpec(bad)
    assert "initial_sped_mps" in str(e.value)
    assert str(bad) in str(e.value)
    assert str(e.value) == cli_error(cli, bad, tmp_path)


def test_a_value_of_the_wrong_type_is_an_error_before_any_run(spec_file, tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text(spec_file.read_text().replace('values = ["paper-fuzzy", "pi"]', 'values = ["paper-fuzzy", 3]'))
    with pytest.raises(absbench.Error, match="controller.kind"):
        absbench.sweep(bad)


def test_more_than_a_million_runs_is_refused_with_the_count(spec_file, tmp_path):
    big = tmp_path / "big.toml"
    extra = "".join(
        f'\n[[axis]]\npath = "{p}"\nfrom = {lo}\nto = {hi}\nstep = {st}\n'
        for p, lo, hi, st in (("duration_s", 5.0, 15.0, 0.1), ("seed", 0, 100, 1),
                              ("surface[0].from_s", 0.0, 0.0, 1.0)))
    big.write_text(spec_file.read_text().replace("[kind.pi]", extra + "\n[kind.pi]")
                   .replace("from = 12.0\nto = 20.0\nstep = 4.0", "from = 10.0\nto = 30.0\nstep = 0.2"))
    spec = absbench.SweepSpec(big)
    assert spec.runs > 10**6
    with pytest.raises(absbench.Error, match=str(spec.runs)):
        spec.run()


def test_the_slurm_recipe_shards_resume_and_merge_give_the_sweep_rows(cli, spec_file, expected, tmp_path):
    """The job-array recipe of python/README.md, with the array tasks run one after the other."""
    n = 3
    for i in range(1, n + 1):
        args = [cli, "sweep", "run", str(spec_file), "--out", str(tmp_path / f"shard-{i}"),
                "--shard", f"{i}/{n}", "--threads", "1", "--quiet", "--resume"]
        subprocess.run(args, check=True, capture_output=True)
    # A requeued task finds its rows written and runs nothing.
    again = subprocess.run(args, check=True, capture_output=True, text=True)
    assert "0 runs written" in again.stdout + again.stderr
    subprocess.run([cli, "sweep", "merge", *[str(tmp_path / f"shard-{i}") for i in range(1, n + 1)],
                    "--out", str(tmp_path / "all")], check=True, capture_output=True)
    t = pa.concat_tables([pq.read_table(p) for p in sorted((tmp_path / "all/runs").glob("*.parquet"))])
    assert sorted(t.to_pylist(), key=lambda r: r["run_index"]) == expected
    assert absbench.sweep(spec_file).to_pylist() == expected


def test_ctrl_c_stops_a_sweep_promptly(spec_file, tmp_path):
    import _thread
    import threading
    import time

    big = tmp_path / "long.toml"
    big.write_text(spec_file.read_text().replace("step = 4.0", "step = 0.01"))  # 3,204 runs
    spec = absbench.SweepSpec(big)
    assert spec.runs == 2 * 801 * 2
    timer = threading.Timer(0.3, _thread.interrupt_main)
    t0 = time.perf_counter()
    timer.start()
    with pytest.raises(KeyboardInterrupt):
        spec.run()
    elapsed = time.perf_counter() - t0
    timer.join()
    assert elapsed < 3.0, elapsed  # the whole sweep takes ≥ 8 s here
