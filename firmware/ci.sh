#!/usr/bin/env bash
# Firmware checks for `make test` (run from the repo root as `bash firmware/ci.sh`, or from
# anywhere). Installs what is missing, then:
#   1. host unit tests of the shared control path (firmware/src) and of its host programs
#      (tools/pil-host, tools/host-check);
#   2. STM32G431 release build and its flash / RAM use;
#   3. QEMU mps2-an386 replay, on the real instruction set, of the controller inputs that
#      host-sim's closed loop of the nominal scenario recorded (switching plant), and of a
#      synthetic stimulus with fault paths; both compared bit for bit with the host's run
#      of the same control path; instructions per tick; the board's telemetry stream
#      (telemetry.bin) checked against the same host run and converted to MCAP by
#      `dsa-sim telemetry-to-mcap`;
#      every fault period of both replays coasts (command and CCR1);
#      `cargo qemu` (the QEMU runner alias) boots the image on a generated stimulus;
#   4. a short processor-in-the-loop case: host-sim's plant closed around the firmware in
#      QEMU for 1000 periods, bit-identical to host-sim's own closed loop
#      (`make pil` / firmware/pil.sh runs the long ones);
#   5. the two-wing PIL: paper Fig. 5D-F's pair scenario with both wings on the board, two
#      host plants and the crossed strings, bit-identical to host-sim's pair loop.
#   6. identify from the board's telemetry of a 2 s PIL run with the chirp drive.
# Exits non-zero on any failure. Cache: firmware/target (or $CARGO_TARGET_DIR).
set -euo pipefail
# shellcheck source=common.sh
source "$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)/common.sh"
cd "$FW"
fw_tools
if command -v arm-none-eabi-size >/dev/null 2>&1; then
    SIZE=arm-none-eabi-size
else
    SIZE=size # GNU size reads any ELF32 little-endian image
fi

# --- 1. host unit tests -------------------------------------------------------------
say "host tests of the control path and of tools/pil-host, tools/host-check"
cargo test --quiet --lib --target "$HOST"
fw_build_pil_host
(cd "$ROOT" && CARGO_TARGET_DIR="$HOST_TGT" \
    cargo test --quiet -p dsa-firmware-pil-host -p dsa-firmware-host-check)

# --- 2. STM32G431 release image ------------------------------------------------------
say "building the STM32G431 firmware (release)"
cargo build --quiet --release --bin stm32g431 --features stm32g431
ELF="$TGT/$THUMB/release/stm32g431"
read -r FLASH RAM < <("$SIZE" -A "$ELF" | awk '
    $1 == ".vector_table" || $1 == ".text" || $1 == ".rodata" { f += $2 }
    $1 == ".data" { f += $2; r += $2 }
    $1 == ".bss" || $1 == ".uninit" { r += $2 }
    END { print f, r }')
"$SIZE" "$ELF"
say "STM32G431 release image: flash $FLASH B ($(awk "BEGIN{printf \"%.1f\", $FLASH/1024}") KiB of 128 KiB, goal < 32 KiB), static RAM $RAM B ($(awk "BEGIN{printf \"%.1f\", $RAM/1024}") KiB of 22 KiB, goal < 8 KiB)"
if [ "$FLASH" -gt $((128 * 1024)) ] || [ "$RAM" -gt $((8 * 1024)) ]; then
    say "FAIL: image does not fit (flash > 128 KiB or static RAM > 8 KiB)"
    exit 1
fi

say "building the STM32G431 firmware with --features defmt (build only; RTT log, panic messages)"
cargo build --quiet --release --bin stm32g431 --features stm32g431,defmt
read -r DFLASH DRAM < <("$SIZE" -A "$TGT/$THUMB/release/stm32g431" | awk '
    $1 == ".vector_table" || $1 == ".text" || $1 == ".rodata" { f += $2 }
    $1 == ".data" { f += $2; r += $2 }
    $1 == ".bss" || $1 == ".uninit" { r += $2 }
    END { print f, r }')
say "STM32G431 release image with defmt: flash $DFLASH B, static RAM $DRAM B (without: $FLASH B, $RAM B)"
if [ "$DFLASH" -gt $((128 * 1024)) ] || [ "$DRAM" -gt $((8 * 1024)) ]; then
    say "FAIL: the defmt image does not fit"
    exit 1
fi
# The plain image is what the size goals and the report above are about: rebuild it last
# so target/.../release/stm32g431 is the image without defmt.
cargo build --quiet --release --bin stm32g431 --features stm32g431

# --- 3. QEMU board: replay and bit-exact comparison ---------------------------------
say "building the QEMU board and the host reference"
fw_build_qemu
fw_build_host_check

RUN="$TGT/qemu-check"
mkdir -p "$RUN/recorded" "$RUN/synthetic"
if [ -n "${DSA_STIMULUS:-}" ]; then
    say "stimulus: $DSA_STIMULUS (given)"
    cp "$DSA_STIMULUS" "$RUN/recorded/stimulus.bin"
else
    # The firmware boots with the mapper's RL compensation on (control::default_config):
    # the recorded scenario's controller must be the same (host-sim's default once its
    # mapper.rl_compensation key exists; the flag makes it so either way).
    say "recording host-sim's closed loop (nominal scenario, RL compensation on, switching plant, 2 s)"
    "$PIL" record "$NOMINAL" --fidelity switching --rl-compensation on \
        --out "$RUN/recorded/stimulus.bin"
fi
say "replaying it in qemu-system-arm (mps2-an386, -icount shift=0)"
fw_replay "$RUN/recorded"
"$CHECK" compare "$RUN/recorded/stimulus.bin" "$RUN/recorded/qemu-out.bin" \
    --telemetry "$RUN/recorded/telemetry.bin" | tee "$RUN/recorded/check.log"
fw_assert_fault_coast "$RUN/recorded" 0
MEAN="$(sed -n 's/.*(control path): mean \([0-9]*\).*/\1/p' "$RUN/recorded/qemu.log")"

say "telemetry stream of the replay through dsa-sim telemetry-to-mcap"
# Sample frames host-check found, one per reported period (it checked that count).
FRAMES="$(sed -n 's/^host-check: telemetry .*: \([0-9]*\) Sample frames.*/\1/p' "$RUN/recorded/check.log")"
PWM_HZ="$(od -An -tu4 --endian=little -j12 -N4 "$RUN/recorded/stimulus.bin" | tr -d ' ')"
"$SIM" telemetry-to-mcap "$RUN/recorded/telemetry.bin" --out "$RUN/recorded/telemetry.mcap" \
    --pwm-hz "$PWM_HZ" --json >"$RUN/recorded/telemetry-summary.json"
if [ -z "$FRAMES" ] || [ "$FRAMES" -eq 0 ] ||
    ! jq -e --argjson n "$FRAMES" --argjson b "$(stat -c %s "$RUN/recorded/telemetry.bin")" \
        '.frames == $n and .decode_errors == 0 and .lost_frames == 0 and .bytes == $b
         and .left.samples == $n and .right.samples == 0 and .status_frames == 0
         and .command_frames == 0' \
        "$RUN/recorded/telemetry-summary.json" >/dev/null; then
    say "FAIL: telemetry-to-mcap summary does not match ${FRAMES:-?} Sample frames, 0 errors, 0 lost:"
    cat "$RUN/recorded/telemetry-summary.json"
    exit 1
fi
say "telemetry (recorded run): $FRAMES Sample frames, $(jq .bytes "$RUN/recorded/telemetry-summary.json") bytes, 0 decode errors, 0 lost; MCAP $RUN/recorded/telemetry.mcap"

say "synthetic stimulus with fault paths (supply dip, NaN sample)"
"$CHECK" gen "$RUN/synthetic/stimulus.bin" --periods 4000 --pwm-hz 2000
fw_replay "$RUN/synthetic"
"$CHECK" compare "$RUN/synthetic/stimulus.bin" "$RUN/synthetic/qemu-out.bin" \
    --telemetry "$RUN/synthetic/telemetry.bin"
# The synthetic stimulus's supply dip and NaN sample give fault periods (11 today).
fw_assert_fault_coast "$RUN/synthetic" 1

say "cargo qemu (the QEMU runner alias, .cargo/config.toml) in an empty directory"
# cargo finds the alias from the working directory, which must be under firmware/.
ALIAS_DIR="$RUN/alias"
case "$ALIAS_DIR" in "$FW"/*) ;; *) ALIAS_DIR="$FW/target/qemu-alias" ;; esac
mkdir -p "$ALIAS_DIR"
ALIAS_OUT="$(cd "$ALIAS_DIR" && rm -f stimulus.bin && cargo --quiet qemu 2>&1)" || {
    echo "$ALIAS_OUT"
    say "FAIL: cargo qemu"
    exit 1
}
echo "$ALIAS_OUT"
if ! grep -q '^qemu board: 400 periods replayed' <<<"$ALIAS_OUT"; then
    say "FAIL: cargo qemu did not boot and replay the generated 400-period stimulus"
    exit 1
fi

if [ -z "$MEAN" ] || [ "$MEAN" -gt 1500 ]; then
    say "FAIL: instructions per control tick '${MEAN}' missing or above the 1500 ceiling"
    exit 1
fi
say "instructions per control tick (recorded run): $MEAN (goal < 1000; 170 MHz, 500 us period)"

# --- 4. processor-in-the-loop, short case --------------------------------------------
say "PIL: host-sim's switching plant around the firmware in QEMU, 1000 periods (RL compensation on)"
fw_pil "$NOMINAL" --fidelity switching --duration-s 0.5 --rl-compensation on
say "PIL: the same with RL compensation off (sent to the board as a SetRlCompensation frame)"
fw_pil "$NOMINAL" --fidelity switching --duration-s 0.5 --rl-compensation off

# --- 5. processor-in-the-loop, both wings --------------------------------------------
say "PIL, both wings: paper Fig. 5D-F (scenarios/fig5_coupled_wings.toml: crossed strings, sync drive 60 deg apart, dSA from 0.5 s), 3000 periods per wing, against host-sim's pair loop"
mkdir -p "$TGT/pil-pair"
fw_pil_pair | tee "$TGT/pil-pair/ci.log"
read -r PL PR PB < <(sed -n 's/.*per tick: left mean \([0-9]*\) max [0-9]*, right mean \([0-9]*\) max [0-9]*, both wings mean \([0-9]*\).*/\1 \2 \3/p' "$TGT/pil-pair/ci.log")
if [ -z "${PB:-}" ] || [ "$PL" -gt 1500 ] || [ "$PR" -gt 1500 ]; then
    say "FAIL: two-wing instructions per control tick '${PL:-?}' / '${PR:-?}' missing or above the 1500 ceiling per wing"
    exit 1
fi
say "instructions per control tick, two-wing PIL: left $PL, right $PR, both wings $PB per period (170 MHz, 500 us period: 85 000 cycles)"

# --- 6. identify from the board's telemetry of a PIL chirp run (issue 12) ------------
# The firmware runs the chirp synchronous drive (SetSyncBand, telemetry revision 1.2) in
# QEMU around host-sim's switching plant (scenarios/nominal.toml: the default robot with
# the lumped wing identify fits, and 0.3 N·mm gearbox Coulomb friction, as
# host-sim/tests/identify.rs); its telemetry.bin goes through
# telemetry-to-mcap; identify reads only those board topics (terminals, duty every second
# period, supply). With Ke and R given: I and k within 2 % of the lumped values, b, Γ, τc
# within 10 % (the issue's tolerances); without them only the groups, I·R/Ke² and k·R/Ke²
# within 2 %. The truth is the default robot's keys (`dsa-sim keys --json`).
say "PIL chirp run (sync.waveform = chirp over SetSyncBand) → telemetry-to-mcap → identify"
ID="$TGT/pil-identify"
COULOMB_N_MM=0.3
mkdir -p "$ID"
timeout 600 "$PIL" pil --kernel "$QEMU_ELF" --dir "$ID" "$NOMINAL" --fidelity switching \
    --rl-compensation on --set sim.mode=sync --set sync.waveform=chirp \
    --set sync.amplitude=0.3 --set sync.chirp_duration_s=2 \
    --set motor.coulomb_n_mm="$COULOMB_N_MM" --duration-s 2 --set sim.analysis_window_s=2 |
    tail -1
"$SIM" telemetry-to-mcap "$ID/telemetry.bin" --out "$ID/telemetry.mcap" --pwm-hz 2000 \
    --json >"$ID/telemetry-summary.json"
"$SIM" keys --json >"$ID/keys.json"
KE="$(jq '.[] | select(.key == "motor.ke_v_s_per_rad") | .default' "$ID/keys.json")"
R_OHM="$(jq '.[] | select(.key == "motor.resistance_ohm") | .default' "$ID/keys.json")"
"$SIM" identify "$ID/telemetry.mcap" --ke-v-s-per-rad "$KE" --resistance-ohm "$R_OHM" \
    --json >"$ID/identify.json"
"$SIM" identify "$ID/telemetry.mcap" --json >"$ID/groups.json"
CHECKED="$(jq -n -r --slurpfile k "$ID/keys.json" --slurpfile id "$ID/identify.json" \
    --slurpfile g "$ID/groups.json" --argjson tc "$COULOMB_N_MM" '
    def key(n): ($k[0][] | select(.key == n) | .default);
    def est(d; n): (d.parameters[] | select(.name == n) | .value);
    def rel(got; want): ((got - want) / want);
    (key("wing.inertia_g_mm2") + key("motor.inertia_g_mm2")) as $i
    | key("motor.resistance_ohm") as $r | key("motor.ke_v_s_per_rad") as $ke
    | [["I", rel(est($id[0]; "inertia_total_g_mm2"); $i), 0.02],
       ["k", rel(est($id[0]; "wing.stiffness_n_mm_per_rad"); key("wing.stiffness_n_mm_per_rad")), 0.02],
       ["b", rel(est($id[0]; "motor.viscous_n_mm_s_per_rad"); key("motor.viscous_n_mm_s_per_rad")), 0.10],
       ["Γ", rel(est($id[0]; "wing.drag_n_mm_s2_per_rad2"); key("wing.drag_n_mm_s2_per_rad2")), 0.10],
       ["τc", rel(est($id[0]; "motor.coulomb_n_mm"); $tc), 0.10],
       ["I·R/Ke²", rel(est($g[0]; "I·R/Ke²"); $i * 1e-9 * $r / ($ke * $ke)), 0.02],
       ["k·R/Ke²", rel(est($g[0]; "k·R/Ke²"); key("wing.stiffness_n_mm_per_rad") * 1e-3 * $r / ($ke * $ke)), 0.02]]
    | (map("\(.[0]) \(.[1] * 10000 | round / 100)%") | join(", ")) + " "
      + (if all(.[]; (.[1] | fabs) < .[2]) and ($id[0].physical) and ($g[0].physical | not)
         then "PASS" else "FAIL" end)')"
say "identify from the PIL telemetry (Ke, R given; then groups only): $CHECKED"
case "$CHECKED" in *PASS) ;; *)
    say "FAIL: identify from the PIL telemetry is outside 2 % (I, k, groups) / 10 % (b, Γ, τc)"
    exit 1 ;;
esac

say "checks: host tests, STM32G431 build and size (and its defmt build), QEMU bit-exact replay and telemetry (recorded and synthetic), telemetry-to-mcap, PIL (one wing and both wings), identify from PIL telemetry"
echo "firmware: 5 passed, 0 failed"
