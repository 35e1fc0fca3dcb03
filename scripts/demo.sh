#!/usr/bin/env bash
# make demo: build the simulator, run the built-in default robot (the blade-element wing)
# and print its frequency, amplitude and lift; then the paper's nominal point of the
# lumped wing the Fig. 3–6C,D results were derived with, write out/nominal.mcap (open it
# in Foxglove with docs/foxglove-layout.json) and print the summary.
set -euo pipefail
cd "$(dirname "$0")/.."

cargo build --release -q -p dsa-sim
SIM=(cargo run --release -q -p dsa-sim --)
mkdir -p out

echo "== the built-in default robot (no scenario file): blade-element wing, μ = 125, r3 = 60 s⁻¹,"
echo "   averaged plant, from a 5° start (docs/physics.md §14: paper 22 Hz / 68°)"
"${SIM[@]}" run --quiet | grep -E '^(scenario|frequency|amplitude) '
echo "   its lift: both wings with their strings on a load cell, stroke-averaged (paper Fig. S1: 91.2 mN)"
"${SIM[@]}" trackway --set trackway.mount=load_cell | grep -E '^(left|right|lift) '
echo
echo "== dsa-sim: nominal point of the lumped wing (μ = 125, r3 = 60 s⁻¹), averaged plant"
"${SIM[@]}" run scenarios/nominal.toml --quiet --out out/nominal.mcap
echo
echo "== the same in the switching plant"
"${SIM[@]}" run scenarios/nominal_switching.toml --quiet --out out/nominal_switching.mcap
echo
echo "== linear stability at the nominal point"
"${SIM[@]}" stability scenarios/nominal.toml
echo
echo "== Fig. 3C: μ sweep at r3 = 60 s⁻¹ → out/fig3c_mu_sweep.csv"
"${SIM[@]}" sweep scenarios/fig3c_mu_sweep.toml --quiet --mu 10:250:25 --r3 60:60:1 --out out/fig3c_mu_sweep.csv
echo "== Fig. 3D: r3 sweep at μ = 125 → out/fig3d_r3_sweep.csv"
"${SIM[@]}" sweep scenarios/fig3c_mu_sweep.toml --quiet --mu 125:125:1 --r3 10:150:29 --out out/fig3d_r3_sweep.csv

# ---------------------------------------------------------------------------------------
# FIGURES: the Python package (venv + maturin, set up idempotently) draws the paper's
# Fig. 3A,B heatmaps next to out/nominal.mcap, and Figs. 3C,D and 3F.
# ---------------------------------------------------------------------------------------
echo
bash python/demo_figure.sh

echo
echo "logs: out/nominal.mcap, out/nominal_switching.mcap (Foxglove layout: docs/foxglove-layout.json)"
echo "figures: out/fig3ab.png, fig3cd.png, fig3f.png, fig4.png, fig5ef.png, fig5gh.png, fig6cd.png, fig6be.png, fig7.png, drive_gain.png"
