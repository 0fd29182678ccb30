"""Shared fixtures: the repository root and the `absbench` command, for comparisons with the CLI."""

import os
import shutil
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="session")
def root() -> Path:
    return ROOT


@pytest.fixture(scope="session")
def cli() -> str:
    """The `absbench` command: $ABSBENCH_BIN, else the workspace's dev build (built if missing)."""
    env = os.environ.get("ABSBENCH_BIN")
    if env:
        return env
    exe = ROOT / "target" / "debug" / "absbench"
    if not exe.exists():
        if shutil.which("cargo") is None:
            pytest.skip("no absbench binary and no cargo to build it")
        subprocess.run(["cargo", "build", "-q", "-p", "absbench"], cwd=ROOT, check=True)
    return str(exe)
