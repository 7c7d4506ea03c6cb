"""Shared paths of the Python tests (run by `make test` from the repository root)."""

import os
import pathlib
import shutil
import subprocess

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
HWB = ROOT / "target" / "release" / "hwb"


@pytest.fixture
def root():
    return ROOT


@pytest.fixture
def hwb_cli():
    """Runs the CLI built by `cargo build --release`; returns the completed process."""

    def run(*args, cwd=None):
        if not HWB.exists():
            pytest.fail(f"{HWB} is missing: `cargo build --release` first (make test does)")
        return subprocess.run([str(HWB), *map(str, args)], capture_output=True, text=True, cwd=cwd)

    return run


@pytest.fixture
def hercules_dir(tmp_path):
    """A fresh copy of the cross-check's Hercules inputs (Hercules writes `outputs/` beside them)."""
    src = ROOT / "tests" / "data" / "hercules"
    dst = tmp_path / "hercules"
    shutil.copytree(src, dst)
    old = os.getcwd()
    os.chdir(dst)
    yield dst
    os.chdir(old)
