#!/usr/bin/env bash
# Processor-in-the-loop (`make pil`): host-sim's plant closed around the firmware's control
# path running in QEMU (mps2-an386, Cortex-M4, -icount shift=0), one exchange per control
# tick over two semihosted named pipes; every run must equal host-sim's own closed loop
# of the same scenario bit for bit (duty, τ_D, ω̂, ..., and the plant's trajectory).
# Runs 6-8 carry both wings: a pair scenario (scenarios/fig5_coupled_wings.toml) through
# the firmware's two-wing path, two host plants with the crossed strings between them,
# equal to host-sim's pair loop (`dsa-sim pair`) bit for bit in both wings.
#
#   bash firmware/pil.sh                      # the standard set below
#   bash firmware/pil.sh [SCENARIO.toml] [--set key=value]... [--fidelity F]
#                        [--duration-s T] [--csv FILE]       # one run of your own
#   bash firmware/pil.sh --pair [SCENARIO.toml] [--set key=value]... # one two-wing run
#
# Installs what is missing (rust target, qemu-system-arm); cache: firmware/target.
set -euo pipefail
# shellcheck source=common.sh
source "$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)/common.sh"
cd "$FW"
fw_tools
say "building the QEMU board and pil-host"
fw_build_qemu
fw_build_pil_host

if [ "${1:-}" = --pair ]; then
    shift
    fw_pil_pair "$@"
    exit 0
fi
if [ $# -gt 0 ]; then
    fw_pil "$@"
    exit 0
fi
START=$(date +%s.%N)
say "PIL 1/9: nominal scenario, switching plant, 10 s (20 000 periods); series in $TGT/pil/nominal-switching.csv"
fw_pil "$NOMINAL" --fidelity switching --duration-s 10 --csv "$TGT/pil/nominal-switching.csv"
say "PIL 2/9: nominal scenario, averaged plant, 2 s"
fw_pil "$NOMINAL" --fidelity averaged --duration-s 2
say "PIL 3/9: retuned over telemetry (mu 100, r3 50/s, kappa 0.4, duty limit 0.6), switching plant, 2 s"
fw_pil "$NOMINAL" --fidelity switching --duration-s 2 --set dsa.mu=100 --set dsa.r3_per_s=50 \
    --set dsa.kappa=0.4 --set mapper.duty_max=0.6
say "PIL 4/9: synchronous drive (sync mode, 0.7 at 22 Hz), switching plant, 2 s"
fw_pil "$NOMINAL" --fidelity switching --duration-s 2 --set sim.mode=sync
# Negative control: a blocked wing (stiff spring, huge inertia, at rest) under synchronous
# drive. The firmware's stall guard (0.25 s of |duty| >= 0.2 without back-EMF) latches and
# coasts; host-sim's loop has no board fault logic and keeps driving. The comparison must
# see it: this run has to FAIL, at the period the guard trips.
say "PIL 5/9: negative control, blocked wing under sync drive: the firmware's stall guard must make it differ from host-sim"
if fw_pil "$NOMINAL" --fidelity averaged --duration-s 1 --set sim.mode=sync --set sim.initial_phi_deg=0 \
    --set wing.stiffness_n_mm_per_rad=10000 --set wing.inertia_g_mm2=1000000 \
    >"$TGT/pil/negative.log" 2>&1; then
    cat "$TGT/pil/negative.log"
    say "FAIL: the negative control matched host-sim; the PIL comparison is not sensitive"
    exit 1
fi
if ! grep -q "values differ" "$TGT/pil/negative.log"; then
    cat "$TGT/pil/negative.log"
    say "FAIL: the negative control failed for another reason than a difference"
    exit 1
fi
say "negative control: $(grep -o 'first: .*' "$TGT/pil/negative.log" | cut -c1-90) (stall guard, as expected)"
say "PIL 6/9: both wings, paper Fig. 5D-F (crossed strings, sync drive 60 deg apart, dSA from 0.5 s), averaged plants, 1.5 s"
fw_pil_pair
say "PIL 7/9: both wings, the same on switching plants"
fw_pil_pair --fidelity switching
say "PIL 8/9: both wings, uncoupled (coupling.strings = none), left wing 1.3x the right's inertia, retuned (mu 100, r3 50/s)"
fw_pil_pair --set coupling.strings=none --set coupling.inertia_ratio=1.3 --set dsa.mu=100 \
    --set dsa.r3_per_s=50
# Negative control of the two-wing path: both wings blocked under synchronous drive; each
# wing's stall guard on the board trips, host-sim's pair loop keeps driving: must FAIL.
say "PIL 9/9: negative control, both wings blocked under sync drive: the board's stall guards must make it differ from host-sim's pair loop"
if fw_pil_pair --duration-s 1 --set sim.switch_mode=none --set sim.initial_phi_deg=0 \
    --set wing.stiffness_n_mm_per_rad=10000 --set wing.inertia_g_mm2=1000000 \
    >"$TGT/pil-pair/negative.log" 2>&1; then
    cat "$TGT/pil-pair/negative.log"
    say "FAIL: the two-wing negative control matched host-sim; the pair comparison is not sensitive"
    exit 1
fi
if ! grep -q "values differ" "$TGT/pil-pair/negative.log"; then
    cat "$TGT/pil-pair/negative.log"
    say "FAIL: the two-wing negative control failed for another reason than a difference"
    exit 1
fi
say "two-wing negative control: $(grep -o 'right wing per-period series: .*' "$TGT/pil-pair/negative.log" | cut -c1-120) (stall guard, as expected)"
say "PIL: 7 runs bit-identical to host-sim (4 single-wing, 3 two-wing), 2 negative controls told apart ($(awk "BEGIN{printf \"%.1f\", $(date +%s.%N) - $START}") s wall)"
