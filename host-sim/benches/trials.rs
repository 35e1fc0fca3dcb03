//! Monte Carlo flight trials (issue 11's benchmark): one iteration flies 2 × 100 trials of
//! 4 s (0.5 s held + 4 s of flight, `scenarios/fig7_trials_open_air.toml`), 100 under the
//! dSA drive and the 100 paired ones under the synchronous drive, in parallel on every
//! core (rayon), without recording. The target on this 2-core machine: under
//! 10 s per iteration. Results: docs/benchmarks.md "Flight trials".
//!
//! `cargo bench -p dsa-sim --bench trials`

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use dsa_core::controller::Mode;
use dsa_sim::studies::trials::{run_trials, TrialOptions};
use dsa_sim::Scenario;

fn trials(c: &mut Criterion) {
    let path = format!(
        "{}/../scenarios/fig7_trials_open_air.toml",
        env!("CARGO_MANIFEST_DIR")
    );
    let s = Scenario::from_toml_file(std::path::Path::new(&path)).expect("scenario");
    let mut g = c.benchmark_group("trials");
    g.sample_size(10);
    // Throughput in flights: criterion's elem/s is flights per second.
    g.throughput(Throughput::Elements(200));
    g.bench_function("2x100_flights_of_4s", |b| {
        b.iter(|| {
            for mode in [Mode::Async, Mode::Sync] {
                let r = run_trials(&s, mode, 100, &TrialOptions::default()).expect("trials");
                assert_eq!(r.n, 100);
            }
        });
    });
    g.finish();
}

criterion_group!(benches, trials);
criterion_main!(benches);
