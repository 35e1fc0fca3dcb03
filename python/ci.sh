#!/usr/bin/env bash
# Python part of `make test`: venv at the repo root, build the extension, run pytest.
# Idempotent: re-running reuses the venv, pip's cache and cargo's target directory.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"
source python/venv.sh

# Release build of the CLI for the "Python equals CLI" test (shares target/ with cargo).
cargo build --release -p dsa-sim --bin dsa-sim
export DSA_SIM_BIN="$ROOT/target/release/dsa-sim"

set +e
python -m pytest -q python/tests "$@"
rc=$?
set -e
if [ "$rc" -eq 5 ]; then
    echo "python/ci.sh: pytest collected no tests" >&2
    exit 1
fi
exit "$rc"
