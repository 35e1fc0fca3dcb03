# dsa-wing: the two commands of the README are `make demo` and `make test`.
# Both install what they need idempotently (rustup target, apt packages, Python venv).
SHELL := /bin/bash
CARGO ?= cargo
THUMB := thumbv7em-none-eabihf

.PHONY: demo test setup-rust fmt-check clippy cargo-test doc-check core-thumb firmware-test python-test bench pil setup-fuzz fuzz-build fuzz-smoke long trials-long freeflight-sensitivity claims-table trials-dt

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

# Fuzzing (fuzz/, cargo-fuzz + libFuzzer, nightly; docs/reliability.md "Fuzzing"). The
# fuzz crate is its own workspace with its own target dir (fuzz/target), so its
# instrumented build is cached apart from the main one (cold: a few minutes).
FUZZ_TARGETS := telemetry_decoder estimator_mapper scenario_toml set_value
FUZZ := cd fuzz && nice -n 10 $(CARGO) +nightly fuzz
FUZZ_SMOKE_S ?= 3
FUZZ_LONG_RUNS ?= 10000000

setup-fuzz: setup-rust
	@rustup toolchain list | grep -q '^nightly' || rustup toolchain install nightly --profile minimal
	@command -v cargo-fuzz >/dev/null || $(CARGO) install cargo-fuzz --locked

fuzz-build: setup-fuzz
	$(FUZZ) build -O

# A few seconds per target, from the seeds in fuzz/seeds/ and the corpus kept in
# fuzz/corpus/ (not in git); any crash fails `make test` and leaves fuzz/artifacts/.
fuzz-smoke: fuzz-build
	@for t in $(FUZZ_TARGETS); do \
	    mkdir -p fuzz/corpus/$$t; \
	    echo "fuzz-smoke: $$t ($(FUZZ_SMOKE_S) s)"; \
	    ( $(FUZZ) run -O $$t corpus/$$t seeds/$$t -- -max_total_time=$(FUZZ_SMOKE_S) \
	        -print_final_stats=1 2>&1 | grep -E '^(stat::number_of_executed_units|stat::average_exec_per_sec)|ERROR|panicked|SUMMARY' ; \
	      exit $${PIPESTATUS[0]} ) || exit 1; \
	done

# Fig. 7F-H: 100 paired flight trials per drive (docs/freeflight.md "Trials" has the
# table); the JSON of each series in out/<scenario>_<drive>.json.
TRIALS_N ?= 100
TRIALS_SCENARIOS ?= scenarios/fig7_trials_cage.toml scenarios/fig7_trials_open_air.toml
trials-long: setup-rust
	$(CARGO) build --release -p dsa-sim --bin dsa-sim
	@mkdir -p out
	@for sc in $(TRIALS_SCENARIOS); do for m in async sync; do \
	    name=$$(basename $$sc .toml); \
	    target/release/dsa-sim trials $$sc --mode $$m --n $(TRIALS_N) --seed 1 --json > out/$${name}_$$m.json || exit 1; \
	    python3 -c 'import json,sys; r=json.load(open(sys.argv[1])); f=r["failures"]; print("%s %s: %d/%d, Wilson 95 %% [%.3f, %.3f], tip_over %d, sinking %d, escape %d" % (r["scenario"], r["mode"], r["successes"], r["n"], r["wilson95"][0], r["wilson95"][1], f["tip_over"], f["sinking"], f["escape"]))' out/$${name}_$$m.json || exit 1; \
	done; done

# Fig. 7 dt halving (issue 11): the trials of each Fig. 7 trials scenario and drive again
# with every step halved (the wing's RK4 250 us instead of 500 us, twice the body
# substeps; the cage's contact substeps 20 -> 40), the same releases and noise seeds; a
# Fisher exact test per outcome (scripts/trials_dt_check.py) must find no difference.
DT_SCENARIOS ?= scenarios/fig7_trials_cage.toml scenarios/fig7_trials_open_air_tethered.toml
trials-dt: setup-rust
	$(CARGO) build --release -p dsa-sim --bin dsa-sim
	@mkdir -p out
	@files=""; for sc in $(DT_SCENARIOS); do for m in async sync; do \
	    name=$$(basename $$sc .toml); \
	    sub=1; grep -q '^layout = "hexagon"' $$sc && sub=20; \
	    target/release/dsa-sim trials $$sc --mode $$m --n $(TRIALS_N) --seed 1 --json > out/dt_$${name}_$$m.json || exit 1; \
	    target/release/dsa-sim trials $$sc --mode $$m --n $(TRIALS_N) --seed 1 --json \
	        --set sim.averaged_step_us=250 --set flight.body_substeps=$$((2 * sub)) > out/dt_$${name}_$${m}_half.json || exit 1; \
	    files="$$files out/dt_$${name}_$$m.json out/dt_$${name}_$${m}_half.json"; \
	done; done; python3 scripts/trials_dt_check.py $$files

# Fig. 7 sensitivity (issue 11 item 4): paired cage trials of both drives for one-at-a-time
# variations about the default robot; out/freeflight-sensitivity.{md,json}
# (docs/freeflight.md "Sensitivity (cage)" has the table). SENS_N trials per drive and row.
SENS_N ?= 100
freeflight-sensitivity: setup-rust
	$(CARGO) run --release -p dsa-sim --example fig7_sensitivity -- --n $(SENS_N) --seed 1 --out out/freeflight-sensitivity

# The long runs: >= 10^7 inputs per target, one after another (docs/reliability.md has the
# figures measured on this machine), the long hypothesis profile, the paper-unknowns
# fit, the Fig. 7 flight trials and the Fig. 7 sensitivity table. Not part of `make test`.
long: fuzz-build trials-long trials-dt freeflight-sensitivity
	@for t in $(FUZZ_TARGETS); do \
	    mkdir -p fuzz/corpus/$$t; \
	    echo "long: $$t ($(FUZZ_LONG_RUNS) inputs)"; \
	    ( $(FUZZ) run -O $$t corpus/$$t seeds/$$t -- -runs=$(FUZZ_LONG_RUNS) \
	        -print_final_stats=1 2>&1 | grep -E '^(stat::number_of_executed_units|stat::average_exec_per_sec)|ERROR|panicked|SUMMARY|Done' ; \
	      exit $${PIPESTATUS[0]} ) || exit 1; \
	done
	HYPOTHESIS_PROFILE=long bash python/ci.sh python/tests/test_hypothesis.py python/tests/test_hypothesis_identify.py
	$(MAKE) claims-table

# The fit of the paper's unknowns, then the whole claims table for the default robot and
# the fitted set (docs/paper-comparison.md, "Fitting the unknowns"): the fit ≈ 400
# objective evaluations (35–80 s), the table ≈ 1 s (release).
claims-table: setup-rust
	mkdir -p out
	$(CARGO) run --release -p dsa-sim --example fit_unknowns -- --max-evals 400 --out out/unknowns_fit.json
	$(CARGO) run --release -p dsa-sim --example claims_table -- --fitted out/unknowns_fit.json --out out/claims_table.md

test: fmt-check clippy cargo-test doc-check core-thumb firmware-test python-test fuzz-smoke
	@echo "make test: all checks passed"

demo: setup-rust
	bash scripts/demo.sh

bench: setup-rust
	$(CARGO) bench --workspace

pil: setup-rust
	bash firmware/pil.sh
