"""absbench.Fis: evaluation over NumPy arrays, with MATLAB's numbers, and errors with file and line."""

import numpy as np
import pytest

import absbench

CONF = "fixtures/fis/conformance"


@pytest.mark.parametrize("name", ["paper_pressure", "paper_road_type", "sugeno_wtaver", "many_terms"])
def test_eval_matches_the_matlab_conformance_numbers(root, name):
    fis = absbench.Fis(root / CONF / f"{name}.fis")
    x = np.loadtxt(root / CONF / f"{name}.inputs.tsv", comments="#", ndmin=2)
    expected = np.loadtxt(root / CONF / f"{name}.expected.tsv", comments="#", ndmin=2)
    y = fis.eval(x)
    assert y.shape == (x.shape[0], len(fis.outputs))
    np.testing.assert_allclose(y, expected.reshape(y.shape), rtol=1e-9, atol=1e-9)


def test_shapes_one_point_a_batch_and_a_grid(root):
    fis = absbench.Fis(root / CONF / "paper_pressure.fis")
    assert len(fis.inputs) == 2 and len(fis.outputs) == 1
    one = fis.eval([0.1, -0.2])
    assert one.shape == (1,)
    grid = np.stack(np.meshgrid(np.linspace(-1, 1, 7), np.linspace(-1, 1, 5)), axis=-1)
    y = fis.eval(grid)
    assert y.shape == (5, 7, 1)
    assert y[2, 3, 0] == fis.eval(grid[2, 3])[0]
    # Non-contiguous and integer input are accepted as float64.
    np.testing.assert_array_equal(fis.eval(grid[:, ::2]), y[:, ::2])
    assert fis.eval(np.array([[0, 0]])).shape == (1, 1)


def test_a_wrong_number_of_inputs_is_an_error_naming_the_file(root):
    fis = absbench.Fis(root / CONF / "paper_pressure.fis")
    with pytest.raises(ValueError, match=r"paper_pressure.fis: the system has 2 inputs.*shape \(4, 3\)"):
        fis.eval(np.zeros((4, 3)))


def test_properties(root):
    fis = absbench.Fis(root / CONF / "paper_pressure.fis", points=51)
    assert fis.points == 51
    assert all(lo <= hi for lo, hi in fis.input_ranges + fis.output_ranges)
    assert "paper_pressure.fis" in repr(fis)


def test_a_bad_fis_file_raises_the_cli_message(root, cli, tmp_path):
    import subprocess

    text = (root / CONF / "paper_pressure.fis").read_text()
    bad = tmp_path / "bad.fis"
    bad.write_text(text.replace("NumRules=", "NumRules=x", 1) if "NumRules=" in text else text + "\n[Rules]\nfoo\n")
    with pytest.raises(absbench.Error) as e:
        absbench.Fis(bad)
    p = subprocess.run([cli, "fis", "check", str(bad)], capture_output=True, text=True)
    assert p.returncode == 2
    assert f"error: {e.value}" in p.stderr
    assert str(e.value).startswith(f"{bad}: line ")
    with pytest.raises(absbench.Error, match="cannot read file"):
        absbench.Fis(tmp_path / "none.fis")
