"""examples/dask_sweep.py on a LocalCluster of 2 workers: the same rows as `absbench sweep run`."""

import sys
from pathlib import Path

import pyarrow.parquet as pq
import pytest

pytest.importorskip("dask.distributed")
from dask.distributed import Client, LocalCluster  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "examples"))
import dask_sweep  # noqa: E402

from test_sweep import expected, spec_file  # noqa: E402,F401  (fixtures)


@pytest.fixture(scope="module")
def client():
    cluster = LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
        dashboard_address=None,
    )
    c = Client(cluster)
    yield c
    c.close()
    cluster.close()


def test_two_workers_give_the_rows_of_absbench_sweep(client, spec_file, expected):
    assert len(client.scheduler_info()["workers"]) == 2
    table = dask_sweep.dask_sweep(client, str(spec_file), batch=5)
    assert table.to_pylist() == expected
    # Both workers took tasks.
    who = client.run(lambda dask_worker: len(dask_worker.data) + dask_worker.state.executed_count)
    assert len(who) == 2 and all(n > 0 for n in who.values())


def test_a_shard_on_the_cluster(client, spec_file, expected):
    table = dask_sweep.dask_sweep(client, str(spec_file), batch=2, shard=(3, 4))
    assert table.to_pylist() == [r for r in expected if r["run_index"] % 4 == 2]


def test_the_command_line_writes_the_rows(client, spec_file, expected, tmp_path, capsys):
    out = tmp_path / "rows.parquet"
    code = dask_sweep.main([str(spec_file), "--out", str(out), "--scheduler", client.scheduler.address])
    assert code == 0
    assert pq.read_table(out).to_pylist() == expected
    assert "12 runs (0 failed)" in capsys.readouterr().out


def test_a_bad_spec_fails_before_any_task(tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text('name = "x"\nscenario = "missing.toml"\n')
    assert dask_sweep.main([str(bad), "--out", str(tmp_path / "o.parquet")]) == 2
    assert "missing.toml" in capsys.readouterr().err
