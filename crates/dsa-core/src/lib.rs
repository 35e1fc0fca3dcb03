//! # dsa-core
//!
//! The actuation core of dsa-wing: everything that runs once per PWM period to turn the
//! motor's own terminal voltages into the next bridge command, with no allocation, no
//! panics on the control path and `f32` arithmetic throughout.
//!
//! The same [`controller::Controller`] runs in the STM32 firmware, in the host
//! simulator's closed loop and in the Python bindings.
//!
//! Data flow per wing and PWM period (see `docs/core-api.md` for the timing model):
//!
//! ```text
//! terminal voltages ──► estimator ──► ω̂ ──► dSA biquad ──► τ_D ──► μ·τ_D ──► duty mapper ──► BridgeCommand
//!                        (back-EMF)                 synchronous drive A·sin(2πft+φ) ──┘
//! ```
//!
//! Physics (Eqs. 1–2 of the paper): the wing obeys `I φ'' + Γ|φ'|φ' + k φ = μ τ_D`, and
//! delayed stretch activation is `τ_D'' + r3(1+κ) τ_D' + κ r3² τ_D = −b0 φ'`, with
//! `b0 = κ r3²` in the paper's raw form or the peak-normalised value of
//! [`dsa::Numerator::PeakNormalized`].
//!
//! ```
//! use dsa_core::controller::{Controller, ControllerConfig, Mode, TickInput};
//! use dsa_core::estimator::TerminalSample;
//!
//! let cfg = ControllerConfig::builder().try_build().unwrap();
//! let mut ctl = Controller::new(cfg);
//! ctl.set_mode(Mode::Async);
//! // Back-EMF of 1 V on the differential pair, sampled where the plan said.
//! let s = [TerminalSample { v1: 1.0, v2: 0.0 }];
//! let out = ctl.tick(&TickInput { sync_samples: &s, supply_v: 15.0 });
//! assert!(out.fault.is_none());
//! assert!(out.omega_valid);
//! ```
#![cfg_attr(not(any(test, feature = "std")), no_std)]

pub mod biquad;
pub mod controller;
pub mod dsa;
pub mod error;
pub mod estimator;
pub mod mapper;
pub mod sync_drive;

pub use error::{ConfigError, Requirement};
