"""fmpy's validation passes for every exported FMU: each controller kind and the bench, FMI 2.0 and
3.0; and the zip has the layout the standard asks for."""

import zipfile

import pytest
from fmpy import read_model_description
from fmpy.validation import validate_fmu

from conftest import KINDS, VERSIONS

UNITS = [("controller", k, v) for v in VERSIONS for k in KINDS] + [
    ("bench", "fig14", v) for v in VERSIONS
]


@pytest.mark.parametrize("key", UNITS, ids=lambda k: "-".join(k))
def test_validate_fmu_passes(fmus, key):
    problems = validate_fmu(str(fmus[key]))
    assert problems == [], f"{fmus[key].name}: {problems}"
    md = read_model_description(str(fmus[key]))
    assert md.fmiVersion.startswith(key[2])
    assert md.coSimulation is not None
    platform = "binaries/linux64/" if key[2] == "2" else "binaries/x86_64-linux/"
    names = zipfile.ZipFile(fmus[key]).namelist()
    assert "modelDescription.xml" in names
    assert any(n.startswith(platform) and n.endswith(".so") for n in names), names
    assert "resources/absbench-fmu.toml" in names, names


def test_validation_can_fail(fmus, tmp_path):
    """A broken model description is reported (the check is not vacuous)."""
    src = fmus[("bench", "fig14", "2")]
    bad = tmp_path / "bad.fmu"
    with zipfile.ZipFile(src) as zin, zipfile.ZipFile(bad, "w") as zout:
        for item in zin.infolist():
            data = zin.read(item.filename)
            if item.filename == "modelDescription.xml":
                data = data.replace(b'causality="output"', b'causality="outpt"', 1)
            zout.writestr(item, data)
    assert validate_fmu(str(bad)) != []
