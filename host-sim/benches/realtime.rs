//! Real-time factor of one wing in each fidelity (simulated seconds per wall second) and
//! sweep throughput (grid points per second on all cores).
//!
//! Each iteration simulates 1 s of the default robot with the lumped wing (`wing.model =
//! "lumped"`, the robot of the docs/benchmarks.md numbers) and, prefixed `blade_element/`,
//! with the built-in default's blade-element wing (synchronised estimator) at the nominal point (2000 PWM
//! periods, synchronised estimator, ADC noise on), without recording traces, so the
//! real-time factor is `1 s / (time per iteration)`. The sweep runs a 4 × 4 (μ, r3) grid of
//! 1 s averaged runs in parallel: points per second = `16 / (time per iteration)`.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use dsa_sim::config::params::{EstimatorMethod, WingModel};
use dsa_sim::sim::{simulate_with, RunOptions};
use dsa_sim::studies::sweep::{sweep, Range, SweepSpec};
use dsa_sim::{Fidelity, Scenario};

fn scenario(fidelity: Fidelity, estimator: EstimatorMethod) -> Scenario {
    scenario_with(WingModel::Lumped, fidelity, estimator)
}

fn scenario_with(wing: WingModel, fidelity: Fidelity, estimator: EstimatorMethod) -> Scenario {
    let mut s = Scenario::defaults();
    s.edit(|p| {
        p.wing.model = wing;
        p.sim.fidelity = fidelity;
        p.estimator.method = estimator;
        p.sim.duration_s = 1.0;
        p.sim.analysis_window_s = 0.5;
    })
    .unwrap();
    s
}

fn realtime(c: &mut Criterion) {
    let mut g = c.benchmark_group("realtime_factor");
    g.sample_size(20);
    // Throughput in "elements" = simulated milliseconds, so criterion's elem/s ÷ 1000 is
    // the real-time factor.
    g.throughput(Throughput::Elements(1000));
    // The lumped wing in every fidelity and estimator (the names of docs/benchmarks.md),
    // then the built-in default robot's blade-element wing with the synchronised estimator,
    // prefixed `blade_element/`, for the ratio in one run.
    let mut cases = Vec::new();
    for fidelity in [Fidelity::Averaged, Fidelity::Switching] {
        for estimator in [EstimatorMethod::Synchronized, EstimatorMethod::FreeRunning] {
            cases.push((WingModel::Lumped, fidelity, estimator));
        }
    }
    for fidelity in [Fidelity::Averaged, Fidelity::Switching] {
        cases.push((
            WingModel::BladeElement,
            fidelity,
            EstimatorMethod::Synchronized,
        ));
    }
    for (wing, fidelity, estimator) in cases {
        let s = scenario_with(wing, fidelity, estimator);
        let prefix = if wing == WingModel::Lumped {
            ""
        } else {
            "blade_element/"
        };
        let name = format!("{prefix}{}/{}", fidelity.name(), estimator.name());
        g.bench_function(name, |b| {
            b.iter(|| {
                simulate_with(
                    &s,
                    &RunOptions {
                        record: false,
                        progress: None,
                    },
                )
                .unwrap()
                .summary
                .frequency_hz
            });
        });
    }
    g.finish();
}

fn sweep_throughput(c: &mut Criterion) {
    let mut g = c.benchmark_group("sweep");
    g.sample_size(10);
    g.throughput(Throughput::Elements(16));
    let spec = SweepSpec {
        base: scenario(Fidelity::Averaged, EstimatorMethod::Synchronized),
        mu: Range {
            start: 50.0,
            stop: 200.0,
            n: 4,
        },
        r3: Range {
            start: 30.0,
            stop: 120.0,
            n: 4,
        },
    };
    g.bench_function("grid_4x4_averaged_1s", |b| {
        b.iter(|| sweep(&spec, None).unwrap().len());
    });
    g.finish();
}

criterion_group!(benches, realtime, sweep_throughput);
criterion_main!(benches);
