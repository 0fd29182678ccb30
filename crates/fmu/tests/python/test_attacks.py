"""Attacks through the FMI interface, each in a subprocess (attack_cases.py) so that a crash of
the host is caught and reported as such: every case must end with an error status and a logged
message, or the documented behaviour, for every unit (a fuzzy and the oracle controller, the
bench), FMI 2.0 and 3.0."""

import pathlib
import signal
import subprocess
import sys
import zipfile

import pytest

from conftest import VERSIONS

HERE = pathlib.Path(__file__).parent
UNITS = [("controller", "paper-fuzzy"), ("controller", "oracle"), ("bench", "fig14")]
CASES = [
    "param_after_init",
    "param_bad_values",
    "int_bool_on_real",
    "step_errors",
    "unknown_vr",
    "terminate_twice",
    "nonfinite_inputs",
]


def attack(*args):
    p = subprocess.run(
        [sys.executable, str(HERE / "attack_cases.py"), *map(str, args)],
        capture_output=True,
        text=True,
        cwd=HERE,
        timeout=300,
    )
    if p.returncode < 0:
        raise AssertionError(
            f"the host crashed ({signal.Signals(-p.returncode).name}) on {args}\n{p.stderr[-3000:]}"
        )
    assert p.returncode == 0 and p.stdout.strip().endswith("OK"), f"{args}\n{p.stdout}\n{p.stderr[-3000:]}"


@pytest.mark.parametrize("v", VERSIONS)
@pytest.mark.parametrize("unit", UNITS, ids=lambda u: u[1])
@pytest.mark.parametrize("case", CASES)
def test_attack(fmus, case, unit, v):
    attack(case, fmus[(unit[0], unit[1], v)])


def tampered(src, dst, edit):
    """A copy of the FMU `src` whose members pass through `edit(name, bytes) -> bytes | None`
    (None drops the member)."""
    with zipfile.ZipFile(src) as zin, zipfile.ZipFile(dst, "w", zipfile.ZIP_DEFLATED) as zout:
        for item in zin.infolist():
            data = edit(item.filename, zin.read(item.filename))
            if data is not None:
                zout.writestr(item, data)


def _malformed_toml(name, data):
    if name.endswith("absbench-fmu.toml"):
        lines = data.decode().splitlines()
        lines.insert(2, "step_s = = 0.01")
        return "\n".join(lines).encode()
    return data


def _wrong_token(name, data):
    if name == "modelDescription.xml":
        text = data.decode()
        for attr in ('guid="', 'instantiationToken="'):
            i = text.find(attr)
            if i >= 0:
                j = i + len(attr)
                return (text[:j] + "0" + text[j + 1 :]).encode()
    return data


def _no_resources(name, data):
    return None if name.startswith("resources/") else data


def _other_library(name, data):
    # The shared library of another product under the FMU's name: loads, but has no FMI functions.
    if name.startswith("binaries/"):
        return pathlib.Path(OTHER_LIBRARY).read_bytes()
    return data


OTHER_LIBRARY = "/usr/lib/x86_64-linux-gnu/libm.so.6"


@pytest.mark.parametrize("v", VERSIONS)
@pytest.mark.parametrize(
    "edit,needle",
    [
        (_malformed_toml, "absbench-fmu.toml"),
        (_wrong_token, "does not match"),
        (_no_resources, "absbench-fmu.toml"),
    ],
    ids=["malformed-toml", "wrong-token", "no-resources"],
)
@pytest.mark.parametrize("unit", [("controller", "paper-fuzzy"), ("bench", "fig14")], ids=lambda u: u[1])
def test_a_tampered_fmu_fails_instantiation_naming_why(fmus, tmp_path, unit, v, edit, needle):
    broken = tmp_path / "tampered.fmu"
    tampered(fmus[(unit[0], unit[1], v)], broken, edit)
    attack("instantiate_fails", broken, needle)


@pytest.mark.skipif(not pathlib.Path(OTHER_LIBRARY).exists(), reason="no libm.so.6 here")
@pytest.mark.parametrize("v", VERSIONS)
def test_another_library_is_refused_by_the_importer_without_a_crash(fmus, tmp_path, v):
    """A library without the FMI functions: fmpy fails to bind them (an exception, not a crash).
    A truncated or corrupt ELF file is another matter: the system's loader (dlopen) may kill the
    host with SIGBUS before any of the library's code runs; nothing in the FMU can prevent it."""
    broken = tmp_path / "other.fmu"
    tampered(fmus[("controller", "paper-fuzzy", v)], broken, _other_library)
    p = subprocess.run(
        [sys.executable, str(HERE / "attack_cases.py"), "instantiate_fails", str(broken), ""],
        capture_output=True,
        text=True,
        cwd=HERE,
        timeout=120,
    )
    assert p.returncode >= 0, f"the host crashed: {p.stderr[-2000:]}"
    assert p.returncode != 0 and "undefined symbol" in p.stderr, p.stderr[-2000:]
