"""Shared fixtures: the `dsa-sim` command-line tool and the scipy reference model."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from collections.abc import Callable
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(REPO / "python" / "benchmarks"))


def _cli_command() -> list[str]:
    exe = os.environ.get("DSA_SIM_BIN") or str(REPO / "target" / "release" / "dsa-sim")
    if Path(exe).is_file() and os.access(exe, os.X_OK):
        return [exe]
    cargo = shutil.which("cargo")
    if cargo is None:
        raise RuntimeError("neither a built dsa-sim binary nor cargo is available")
    return [cargo, "run", "--quiet", "--release", "-p", "dsa-sim", "--manifest-path",
            str(REPO / "Cargo.toml"), "--"]


@pytest.fixture(scope="session")
def cli() -> Callable[..., subprocess.CompletedProcess[str]]:
    """Runs ``dsa-sim ARGS...`` (the release binary) and returns the completed process."""
    base = _cli_command()

    def run(*args: str, check: bool = True) -> subprocess.CompletedProcess[str]:
        p = subprocess.run(base + list(args), capture_output=True, text=True, cwd=REPO)
        if check and p.returncode != 0:
            raise AssertionError(f"dsa-sim {' '.join(args)} failed ({p.returncode}):\n{p.stderr}")
        return p

    return run


@pytest.fixture(scope="session")
def cli_json(cli: Callable[..., subprocess.CompletedProcess[str]]) -> Callable[..., object]:
    """Runs ``dsa-sim ARGS... --json`` and parses its standard output."""

    def run(*args: str) -> object:
        return json.loads(cli(*args, "--json").stdout)

    return run
