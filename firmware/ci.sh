#!/usr/bin/env bash
# Firmware checks for `make test` (run from the repo root as `bash firmware/ci.sh`, or from
# anywhere). Installs what is missing, then:
#   1. host unit tests of the shared control path (firmware/src/control, src/stimulus.rs);
#   2. STM32G431 release build and its flash / RAM use;
#   3. QEMU mps2-an386 build, stimulus replay on the real instruction set, bit-exact
#      comparison with the host's run of the same control path, instructions per tick.
# Exits non-zero on any failure. Cache: firmware/target.
set -euo pipefail

FW="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
cd "$FW"
THUMB=thumbv7em-none-eabihf
say() { echo "firmware-ci: $*"; }

# --- tools (idempotent) -------------------------------------------------------------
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
if command -v arm-none-eabi-size >/dev/null 2>&1; then
    SIZE=arm-none-eabi-size
else
    SIZE=size # GNU size reads any ELF32 little-endian image
fi
HOST="$(rustc -vV | sed -n 's/^host: //p')"

# --- 1. host unit tests -------------------------------------------------------------
say "host tests of the control path"
cargo test --quiet --lib --target "$HOST"

# --- 2. STM32G431 release image ------------------------------------------------------
say "building the STM32G431 firmware (release)"
cargo build --quiet --release --bin stm32g431 --features stm32g431
ELF="target/$THUMB/release/stm32g431"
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

# --- 3. QEMU board: replay and bit-exact comparison ---------------------------------
say "building the QEMU board and the host reference"
cargo build --quiet --release --bin qemu --features qemu
(cd host-check && CARGO_TARGET_DIR="$FW/target/host-check" \
    cargo build --quiet --release --target "$HOST")
CHECK="$FW/target/host-check/$HOST/release/dsa-firmware-host-check"

RUN="$FW/target/qemu-check"
mkdir -p "$RUN"
rm -f "$RUN/qemu-out.bin"
if [ -n "${DSA_STIMULUS:-}" ]; then
    say "stimulus: $DSA_STIMULUS (recorded)"
    cp "$DSA_STIMULUS" "$RUN/stimulus.bin"
else
    "$CHECK" gen "$RUN/stimulus.bin" --periods 4000 --pwm-hz 2000
fi
say "running the control path in qemu-system-arm (mps2-an386, -icount shift=0)"
(cd "$RUN" && timeout 300 qemu-system-arm -cpu cortex-m4 -machine mps2-an386 -nographic \
    -monitor none -serial none -icount shift=0 \
    -semihosting-config enable=on,target=native \
    -kernel "$FW/target/$THUMB/release/qemu") | tee "$RUN/qemu.log"
"$CHECK" compare "$RUN/stimulus.bin" "$RUN/qemu-out.bin"

MEAN="$(sed -n 's/.*(control path): mean \([0-9]*\).*/\1/p' "$RUN/qemu.log")"
if [ -z "$MEAN" ] || [ "$MEAN" -gt 1500 ]; then
    say "FAIL: instructions per control tick '${MEAN}' missing or above the 1500 ceiling"
    exit 1
fi
say "instructions per control tick: $MEAN (goal < 1000; 170 MHz, 500 us period)"
say "checks: host tests, STM32G431 build and size, QEMU bit-exact replay"
echo "firmware: 3 passed, 0 failed"
