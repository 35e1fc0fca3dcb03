//! Prints the dSA biquad of the default controller and the paper's Eq. 3 threshold for
//! the lumped-wing robot (I = 1141 g·mm², k = 12.9 N·mm/rad, PHYSICS-NOTES §3; the default
//! robot's blade-element wing has 1114 g·mm², host-sim docs/physics.md §14).
//!
//! `cargo run -p dsa-core --example coefficients`

use dsa_core::controller::ControllerConfig;
use dsa_core::dsa::Numerator;

fn main() {
    let cfg = match ControllerConfig::builder().try_build() {
        Ok(c) => c,
        Err(e) => {
            eprintln!("invalid default configuration: {e}");
            std::process::exit(2);
        }
    };
    let p = cfg.dsa();
    let q = p.design();
    println!(
        "dSA: mu = {}, r3 = {} 1/s, kappa = {}, T = {} s, numerator {:?} (b0 = {:.3}), {:?}",
        p.mu(),
        p.r3_per_s(),
        p.kappa(),
        p.sample_period_s(),
        p.numerator(),
        p.numerator_gain(),
        p.discretization()
    );
    println!(
        "biquad (H = (b0 + b1 z^-1 + b2 z^-2)/(1 + a1 z^-1 + a2 z^-2)): b0 = {:e}, b1 = {:e}, b2 = {:e}, a1 = {:e}, a2 = {:e}",
        q.b0, q.b1, q.b2, q.a1, q.a2
    );
    println!("peak time t0 = {:.4} ms", p.peak_time_s() * 1e3);
    let (inertia, k) = (1141e-9, 12.9e-3);
    let raw = p.to_builder().numerator(Numerator::Raw).try_build();
    if let Ok(raw) = raw {
        println!(
            "Eq. 3 threshold (undamped wing, raw numerator): mu_c = {:.3e} N·m·s/rad ({})",
            raw.paper_threshold_mu(inertia, k),
            if raw.paper_threshold_mu(inertia, k) < 0.0 {
                "negative: unstable for every mu > 0 without linear damping"
            } else {
                "positive"
            }
        );
    }
}
