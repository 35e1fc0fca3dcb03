//! # dsa-sim
//!
//! Host simulator for the self-excited (delayed stretch activation) flapping wing of
//! Yang et al., *Self-excited actuation enables adaptive and resilient flapping-wing
//! flight*. It closes the loop around the very same [`dsa_core::controller::Controller`]
//! the firmware runs, feeding it only the motor's terminal voltages through an ADC model.
//!
//! - Plant: [`motor`] (RL winding, H-bridge drive/coast/brake with body-diode clamping),
//!   [`adc`] (divider, range, resolution, seeded noise, sample instants), [`wing`]
//!   (`I φ'' + b φ' + Γ|φ'|φ' + k φ = τ`, stroke stops), at two fidelities ([`plant`]).
//! - [`scenario`]: every parameter as a `section.name_unit` key over the default robot
//!   ([`params`]).
//! - [`sim`]: the closed loop (around dsa-core's `Controller`, or any [`TickController`]
//!   such as the firmware in QEMU), [`analysis`]: steady frequency/amplitude,
//!   [`stability`](mod@stability): linearisation and Hopf thresholds,
//!   [`sweep`](mod@sweep): (μ, r3) grids in parallel, [`calibrate`](mod@calibrate): a
//!   monotone back-EMF → speed table fitted as a QP.
//! - [`mcap_out`]: MCAP logs for Foxglove; [`telemetry_capture`]: recorded firmware
//!   telemetry to the same topics; [`cli`]: the scenario options shared by the tools.
//!
//! ```
//! use dsa_sim::{simulate, Scenario};
//! let mut s = Scenario::defaults();
//! s.set("sim.duration_s", "0.6").unwrap();
//! s.set("sim.analysis_window_s", "0.3").unwrap();
//! let run = simulate(&s).unwrap();
//! assert!(run.summary.oscillating);
//! ```

pub mod adc;
pub mod analysis;
pub mod calibrate;
pub mod cli;
pub mod collision;
pub mod contact;
pub mod coupling;
pub mod damage;
pub mod error;
pub mod force_sensor;
pub mod inertia_ratio;
pub mod mcap_out;
pub mod motor;
pub mod pair;
pub mod params;
pub mod plant;
pub mod scenario;
pub mod sim;
pub mod stability;
pub mod sweep;
pub mod telemetry_capture;
pub mod units;
pub mod wing;

pub use calibrate::{calibrate, CalibrationFit, CalibrationOptions};
pub use error::SimError;
pub use mcap_out::write_mcap;
pub use scenario::{Fidelity, Scenario, Value};
pub use sim::{
    simulate, simulate_with, simulate_with_controller, Run, RunOptions, Summary, TickController,
    Trace,
};
pub use stability::{stability, StabilityReport};
pub use sweep::{sweep, SweepPoint, SweepSpec};
