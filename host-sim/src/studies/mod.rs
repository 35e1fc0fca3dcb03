//! The paper's experiments, one file per figure, each naming its figure, its scenario
//! files and its test.
//!
//! - [`stability`](mod@stability): linearisation, eigenvalues and the Hopf thresholds
//!   (Eq. 3; the white curve of Fig. 3A,B).
//! - [`sweep`](mod@sweep): (μ, r3) grids in parallel (Fig. 3A–D).
//! - [`inertia_beam`]: the inertial beam of Fig. 3F (frequency tracks √(k/I)).
//! - [`collision`]: the obstacle-angle sweep of Fig. 4.
//! - [`pair`]: two wings coupled by crossed strings (Fig. 5A–F).
//! - [`inertia_ratio`]: two wings of unequal inertia (Fig. 5G,H).
//! - [`damage`]: wing damage, dSA against an untuned synchronous drive (Fig. 6C,D).
//! - [`trackway`]: the robot on the vertical trackway, two wings lifting a body (Fig. 6B,E).
//! - [`calibrate`](mod@calibrate): the back-EMF → speed calibration run and its monotone
//!   fit (a QP solved with Clarabel; Methods).
//! - [`identify`]: wing and motor parameters from a log (constrained least squares with
//!   Clarabel), the robot as a scenario file.
//! - [`tune`]: μ and r3 for a target frequency and amplitude (linear analysis bounds the
//!   region, the simulator refines).
//! - [`unknowns`]: the paper's unknowns (κ, inertia split, losses, L) fitted to its
//!   reported numbers (weighted least squares over simulator runs, Nelder–Mead; `make long`).

pub mod calibrate;
pub mod collision;
pub mod damage;
pub mod identify;
pub mod inertia_beam;
pub mod inertia_ratio;
pub mod pair;
pub mod stability;
pub mod sweep;
pub mod trackway;
pub mod tune;
pub mod unknowns;
