"""The figures module writes PNGs (coarse grids here; the full ones in `make demo`)."""

from __future__ import annotations

import subprocess
import sys

import numpy as np

import dsa_wing
from dsa_wing import figures

PNG = b"\x89PNG\r\n\x1a\n"


def _is_png(path) -> bool:
    with open(path, "rb") as f:
        return f.read(8) == PNG


def test_fig3ab_from_a_given_sweep(tmp_path):
    res = dsa_wing.sweep(np.linspace(40, 200, 5), np.linspace(20, 120, 4), duration_s=0.8)
    out = figures.fig3ab(tmp_path / "a" / "fig3ab.png", result=res)
    assert _is_png(out)


def test_line_sweeps_and_beam(tmp_path):
    assert _is_png(figures.fig3cd(tmp_path / "cd.png", mu=[60, 125, 200], r3=[30, 60, 120]))
    assert _is_png(figures.fig3f(tmp_path / "f.png", inertia_g_mm2=[612, 854]))
    assert figures.scenario_path("fig3f_inertia_beam").endswith("scenarios/fig3f_inertia_beam.toml")
    assert figures.resonance_hz() == np.sqrt(12.9e-3 / 1141e-9) / (2 * np.pi)


def test_module_entry_point(tmp_path):
    p = subprocess.run(
        [sys.executable, "-m", "dsa_wing.figures", "--out", str(tmp_path), "--quick",
         "--only", "fig3ab"],
        capture_output=True, text=True, check=True,
    )
    assert "fig3ab.png" in p.stdout
    assert _is_png(tmp_path / "fig3ab.png")
