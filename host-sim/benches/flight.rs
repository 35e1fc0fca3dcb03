//! One free flight (issue 11's benchmark unit): the open-air dSA and synchronous scenarios,
//! 0.5 s held + 4 s of flight (9000 PWM periods, two wing loops, the 6-DoF body), without
//! recording. The budget is 2 × 100 such trials in under 10 s on two cores, i.e.
//! under 100 ms of CPU per trial (50 ms asked for one).

use criterion::{criterion_group, criterion_main, Criterion};
use dsa_sim::sim::RunOptions;
use dsa_sim::studies::flight::{simulate_flight, Release};
use dsa_sim::Scenario;

fn flight(c: &mut Criterion) {
    let mut g = c.benchmark_group("flight");
    g.sample_size(20);
    for drive in ["async", "sync"] {
        let path = format!(
            "{}/../scenarios/fig7_open_air_{drive}.toml",
            env!("CARGO_MANIFEST_DIR")
        );
        let s = Scenario::from_toml_file(std::path::Path::new(&path)).unwrap();
        g.bench_function(format!("open_air_{drive}_4s"), |b| {
            b.iter(|| {
                simulate_flight(
                    &s,
                    &Release::default(),
                    &RunOptions {
                        record: false,
                        progress: None,
                    },
                )
                .unwrap()
                .summary
                .max_height_mm
            });
        });
    }
    g.finish();
}

criterion_group!(benches, flight);
criterion_main!(benches);
