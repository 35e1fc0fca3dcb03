//! Property tests: no sequence of inputs, however bad, panics or yields a non-finite or
//! out-of-limit duty; on a fault the command is Coast.

use dsa_core::controller::{Controller, ControllerConfig, Mode, TickInput};
use dsa_core::dsa::{Discretization, DsaParams, Numerator};
use dsa_core::estimator::{EstimatorConfig, FreeRunningConfig, TerminalSample};
use dsa_core::mapper::{BridgeCommand, MapperConfig, MappingMode};
use proptest::prelude::*;

fn any_f32() -> impl Strategy<Value = f32> {
    prop_oneof![
        4 => -20.0f32..20.0,
        1 => Just(f32::NAN),
        1 => Just(f32::INFINITY),
        1 => Just(f32::NEG_INFINITY),
        1 => any::<f32>(),
        1 => Just(1e30f32),
    ]
}

#[derive(Debug, Clone)]
enum Step {
    Tick {
        samples: Vec<(f32, f32)>,
        supply: f32,
    },
    Adc(f32, f32),
    Mode(u8),
}

fn step() -> impl Strategy<Value = Step> {
    prop_oneof![
        6 => (prop::collection::vec((any_f32(), any_f32()), 0..12), prop_oneof![3 => 10.0f32..18.0, 1 => any_f32()])
            .prop_map(|(samples, supply)| Step::Tick { samples, supply }),
        3 => (any_f32(), any_f32()).prop_map(|(a, b)| Step::Adc(a, b)),
        1 => (0u8..3).prop_map(Step::Mode),
    ]
}

fn config(free: bool, torque: bool, mu: f32, r3: f32, kappa: f32) -> Option<ControllerConfig> {
    let dsa = DsaParams::builder()
        .mu(mu)
        .r3_per_s(r3)
        .kappa(kappa)
        .numerator(if torque {
            Numerator::Raw
        } else {
            Numerator::PeakNormalized
        })
        .discretization(if free {
            Discretization::Bilinear { prewarp_hz: None }
        } else {
            Discretization::ZeroOrderHold
        })
        .try_build()
        .ok()?;
    let mut b = ControllerConfig::builder().dsa(dsa);
    if free {
        b = b.estimator(EstimatorConfig::FreeRunning(FreeRunningConfig::default()));
    }
    if torque {
        b = b.mapper(MapperConfig {
            mode: MappingMode::Torque {
                torque_per_unit_n_m: 1e-4,
                resistance_ohm: 9.0,
                kt_n_m_per_a: 0.0157,
                ke_v_s_per_rad: 0.0157,
            },
            ..MapperConfig::default()
        });
    }
    b.try_build().ok()
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    #[test]
    fn never_panics_never_non_finite(
        free in any::<bool>(),
        torque in any::<bool>(),
        mu in 0.0f32..1e4,
        r3 in 1.0f32..900.0,
        kappa in 0.05f32..5.0,
        steps in prop::collection::vec(step(), 1..200),
    ) {
        let Some(cfg) = config(free, torque, mu, r3, kappa) else { return Ok(()); };
        let duty_max = cfg.mapper().duty_max;
        let mut c = Controller::new(cfg);
        for s in steps {
            match s {
                Step::Adc(a, b) => c.on_adc_sample(TerminalSample { v1: a, v2: b }),
                Step::Mode(m) => c.set_mode(match m { 0 => Mode::Off, 1 => Mode::Async, _ => Mode::Sync }),
                Step::Tick { samples, supply } => {
                    let s: Vec<TerminalSample> = samples.iter().map(|&(v1, v2)| TerminalSample { v1, v2 }).collect();
                    let o = c.tick(&TickInput { sync_samples: &s, supply_v: supply });
                    prop_assert!(o.duty.is_finite());
                    prop_assert!(o.duty.abs() <= duty_max);
                    prop_assert!(o.tau_d.is_finite());
                    prop_assert!(o.omega_est.is_finite());
                    prop_assert!(o.next_plan.first_offset_s.is_finite());
                    if o.fault.is_some() {
                        prop_assert_eq!(o.command, BridgeCommand::Coast);
                    }
                }
            }
        }
    }

    // Any builder input either validates or names a field; a validated config always
    // designs a stable filter.
    #[test]
    fn validated_configs_design_stable_filters(
        mu in any_f32(), r3 in any_f32(), kappa in any_f32(), pwm in any_f32(), duty_max in any_f32(),
    ) {
        let dsa = DsaParams::builder().mu(mu).r3_per_s(r3).kappa(kappa).try_build();
        let Ok(dsa) = dsa else { return Ok(()); };
        let cfg = ControllerConfig::builder()
            .dsa(dsa)
            .pwm_hz(pwm)
            .mapper(MapperConfig { duty_max, ..MapperConfig::default() })
            .try_build();
        match cfg {
            Ok(cfg) => {
                let q = Controller::new(cfg).coefficients().to_owned();
                prop_assert!(q.is_stable());
            }
            Err(e) => prop_assert!(!e.field.is_empty()),
        }
    }
}
