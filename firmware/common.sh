# Shared by firmware/ci.sh and firmware/pil.sh (sourced, not run): tools, paths, builds.
# Cache: $CARGO_TARGET_DIR if set, else firmware/target for the firmware and the root
# workspace's target/ for its host programs (tools/host-check, tools/pil-host, dsa-sim).

FW="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
ROOT="$(cd "$FW/.." && pwd)"
THUMB=thumbv7em-none-eabihf
HOST_TGT="${CARGO_TARGET_DIR:-$ROOT/target}"
# The single-wing PIL runs' robot: the default robot with the lumped wing (wing.model =
# "lumped"; the default is the blade-element wing since issue 10), which these checks and
# their negative controls (wing.inertia_g_mm2 = 1e6) were set up with.
NOMINAL="$ROOT/scenarios/nominal.toml"
TGT="${CARGO_TARGET_DIR:-$FW/target}"
export CARGO_TARGET_DIR="$TGT"
say() { echo "firmware: $*"; }

# --- tools (idempotent) -------------------------------------------------------------
fw_tools() {
    if ! rustup target list --installed | grep -qx "$THUMB"; then
        say "installing rust target $THUMB"
        rustup target add "$THUMB"
    fi
    if ! command -v qemu-system-arm >/dev/null 2>&1; then
        say "installing qemu-system-arm"
        export DEBIAN_FRONTEND=noninteractive
        apt-get update -qq >/dev/null
        apt-get install -y -qq qemu-system-arm >/dev/null
    fi
    if ! command -v jq >/dev/null 2>&1; then
        say "installing jq"
        export DEBIAN_FRONTEND=noninteractive
        apt-get update -qq >/dev/null
        apt-get install -y -qq jq >/dev/null
    fi
    if ! command -v mkfifo >/dev/null 2>&1; then
        say "FAIL: mkfifo (coreutils) is needed for the PIL pipes"
        return 1
    fi
    HOST="$(rustc -vV | sed -n 's/^host: //p')"
    QEMU_ELF="$TGT/$THUMB/release/qemu"
    CHECK="$HOST_TGT/release/dsa-firmware-host-check"
    PIL="$HOST_TGT/debug/dsa-pil"
    SIM="$HOST_TGT/debug/dsa-sim"
}

# --- builds -------------------------------------------------------------------------
# The QEMU board image (release, as the STM32G431's: opt-level z, fat LTO).
fw_build_qemu() {
    (cd "$FW" && cargo build --quiet --release --bin qemu --features qemu)
}

# tools/host-check: synthetic stimulus and the bit-exact reference of the replay (root
# workspace, release).
fw_build_host_check() {
    (cd "$ROOT" && CARGO_TARGET_DIR="$HOST_TGT" \
        cargo build --quiet --release -p dsa-firmware-host-check)
}

# tools/pil-host (dsa-pil): host-sim's plant around the QEMU board, and the recorder of
# host-sim's closed loop; and host-sim's own CLI `dsa-sim` (for `telemetry-to-mcap`). Both
# in the root workspace's dev profile, which `cargo test --workspace` has already built.
fw_build_pil_host() {
    (cd "$ROOT" && CARGO_TARGET_DIR="$HOST_TGT" \
        cargo build --quiet -p dsa-firmware-pil-host -p dsa-sim --bin dsa-pil --bin dsa-sim)
}

# Runs the QEMU board in replay mode in directory $1 (stimulus.bin → qemu-out.bin,
# telemetry.bin).
fw_replay() {
    local dir="$1"
    rm -f "$dir/qemu-out.bin" "$dir/telemetry.bin"
    (cd "$dir" && timeout 300 qemu-system-arm -cpu cortex-m4 -machine mps2-an386 -nographic \
        -monitor none -serial none -icount shift=0 \
        -semihosting-config enable=on,target=native,arg=qemu \
        -kernel "$QEMU_ELF") | tee "$dir/qemu.log"
}

# Asserts that every fault period of a replay in directory $1 coasts: in each 48-byte
# record of qemu-out.bin (src/stimulus.rs: period, duty, tau_d, u, omega, valid, command,
# en_ticks, plan count, plan first, events, faults) with faults != 0 the applied command
# is coast (0) and CCR1 is 0 ticks (EN low all period). $2: fewest fault periods expected.
fw_assert_fault_coast() {
    local out="$1/qemu-out.bin" min="${2:-0}" res
    res="$(od -An -v -tu4 -w48 "$out" | awk '
        NF != 12 { bad_len = 1 }
        $12 != 0 { n++; if ($7 != 0 || $8 != 0) { bad++; if (!have) { first = $1; have = 1 } } }
        END { printf "%d %d %d %d\n", n, bad, first, bad_len }')"
    read -r n bad first bad_len <<<"$res"
    if [ "$bad_len" -ne 0 ] || [ "$bad" -ne 0 ] || [ "$n" -lt "$min" ]; then
        say "FAIL: $out: $n fault periods (at least $min expected), $bad not coasting (first: period $first)"
        return 1
    fi
    say "$out: all $n fault periods coast (command coast, CCR1 = 0)"
}

# One PIL run: dsa-pil pil with the remaining arguments, in $TGT/pil.
fw_pil() {
    mkdir -p "$TGT/pil"
    timeout 600 "$PIL" pil --kernel "$QEMU_ELF" --dir "$TGT/pil" "$@"
}

# One two-wing PIL run: dsa-pil pil-pair with the remaining arguments (default scenario
# scenarios/fig5_coupled_wings.toml), in $TGT/pil-pair.
fw_pil_pair() {
    mkdir -p "$TGT/pil-pair"
    timeout 600 "$PIL" pil-pair --kernel "$QEMU_ELF" --dir "$TGT/pil-pair" "$@"
}
