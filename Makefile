# dsa-wing: the two commands of the README are `make demo` and `make test`.
# Both install what they need idempotently (rustup target, apt packages, Python venv).
SHELL := /bin/bash
CARGO ?= cargo
THUMB := thumbv7em-none-eabihf

.PHONY: demo test setup-rust fmt-check clippy cargo-test doc-check core-thumb firmware-test python-test bench pil

setup-rust:
	@command -v rustup >/dev/null || { echo "rustup is required (https://rustup.rs)"; exit 1; }
	@rustup target list --installed | grep -q $(THUMB) || rustup target add $(THUMB)
	@rustup component list --installed | grep -q rustfmt || rustup component add rustfmt
	@rustup component list --installed | grep -q clippy || rustup component add clippy

fmt-check: setup-rust
	$(CARGO) fmt --all -- --check
	cd firmware && $(CARGO) fmt --all -- --check

clippy: setup-rust
	$(CARGO) clippy --workspace --all-targets -- -D warnings

cargo-test: setup-rust
	$(CARGO) test --workspace

# Rustdoc of the workspace, broken intra-doc links included, as errors.
doc-check: setup-rust
	RUSTDOCFLAGS="-D warnings" $(CARGO) doc --workspace --no-deps --quiet

# The no_std core must build for the MCU target.
core-thumb: setup-rust
	$(CARGO) build -p dsa-core --target $(THUMB) --release
	$(CARGO) build -p dsa-telemetry --target $(THUMB) --release

firmware-test: setup-rust
	bash firmware/ci.sh

python-test: setup-rust
	bash python/ci.sh

test: fmt-check clippy cargo-test doc-check core-thumb firmware-test python-test
	@echo "make test: all checks passed"

demo: setup-rust
	bash scripts/demo.sh

bench: setup-rust
	$(CARGO) bench --workspace

pil: setup-rust
	bash firmware/pil.sh
