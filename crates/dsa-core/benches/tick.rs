//! Host cost of one control tick (synchronised estimator, 4 samples, Async mode) and of
//! the paper's free-running path (5 ADC samples + tick). On-target instruction counts
//! come from the QEMU board (`firmware/ci.sh`).

use criterion::{criterion_group, criterion_main, Criterion};
use dsa_core::controller::{Controller, ControllerConfig, Mode, TickInput};
use dsa_core::estimator::{EstimatorConfig, FreeRunningConfig, TerminalSample};
use std::hint::black_box;

fn bench(c: &mut Criterion) {
    let cfg = ControllerConfig::builder()
        .try_build()
        .expect("defaults are valid");
    let mut ctl = Controller::new(cfg);
    ctl.set_mode(Mode::Async);
    let mut k = 0u32;
    c.bench_function("tick_sync_4_samples", |b| {
        b.iter(|| {
            k = k.wrapping_add(1);
            let v = (k % 200) as f32 * 0.02 - 2.0;
            let s = [TerminalSample { v1: v, v2: 0.0 }; 4];
            black_box(ctl.tick(&TickInput {
                sync_samples: black_box(&s),
                supply_v: 15.0,
            }))
        })
    });
    let cfg = ControllerConfig::builder()
        .estimator(EstimatorConfig::FreeRunning(FreeRunningConfig::default()))
        .try_build()
        .expect("defaults are valid");
    let mut ctl = Controller::new(cfg);
    ctl.set_mode(Mode::Async);
    c.bench_function("tick_free_running_5_samples", |b| {
        b.iter(|| {
            k = k.wrapping_add(1);
            let v = (k % 200) as f32 * 0.02 - 2.0;
            for i in 0..5 {
                let on = if i < 3 { 15.0 } else { v };
                ctl.on_adc_sample(black_box(TerminalSample { v1: on, v2: 0.0 }));
            }
            black_box(ctl.tick(&TickInput {
                sync_samples: &[],
                supply_v: 15.0,
            }))
        })
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
