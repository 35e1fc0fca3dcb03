# Sourced by python/ci.sh and python/demo_figure.sh (from the repo root): create .venv if
# needed, install the Python tools from PyPI, build and install the extension (release).
VENV="$ROOT/.venv"
if [ ! -x "$VENV/bin/python" ]; then
    python3 -m venv "$VENV"
fi
# shellcheck disable=SC1091
source "$VENV/bin/activate"
STAMP="$VENV/.dsa-wing-deps"
DEPS="maturin>=1.9.4,<2 numpy scipy matplotlib pytest hypothesis mcap pandas xarray nbclient nbformat ipykernel dask distributed"
if [ ! -f "$STAMP" ] || [ "$(cat "$STAMP")" != "$DEPS" ]; then
    python -m pip install --quiet --upgrade pip
    # shellcheck disable=SC2086
    python -m pip install --quiet $DEPS
    echo "$DEPS" > "$STAMP"
fi
# maturin sets PYO3_BUILD_EXTENSION_MODULE and reuses the workspace's target/ directory.
# Its log is shown only when the build fails.
if ! (cd "$ROOT/python" && maturin develop --release --quiet) > "$VENV/maturin.log" 2>&1; then
    cat "$VENV/maturin.log" >&2
    echo "python: maturin develop failed (log above)" >&2
    exit 1
fi
