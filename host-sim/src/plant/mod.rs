//! The physical plant: one file per model, each with its equations and sources.
//!
//! - [`motor`]: RL winding, back-EMF, H-bridge drive / coast / brake with body-diode
//!   clamping; [`adc`]: terminal dividers, range, resolution, seeded noise, sample instants;
//!   [`wing`]: `I φ'' + b φ' + Γ|φ'|φ' + k φ = τ` with stroke stops; [`blade_element`]:
//!   the wing's geometry, quasi-steady lift and drag, passive pitch (`wing.model`);
//!   [`contact`]: the rigid obstacle of Fig. 4 (penalty contact); [`coupling`]: the crossed
//!   strings of Fig. 5; [`cage`]: the free-flight cage of Fig. 7E (wing–pole contact with
//!   the wing's compliance and friction, body contact); [`hold`]: a hand holding the wing (issue 9's catch); [`force_sensor`]:
//!   the load cell and its Kaiser FIR; [`trackway`]: the body on the vertical rails of Fig. 6
//!   (floor, top stop, friction, tether).
//! - [`fidelity`]: the motor + wing plant at two fidelities behind one interface (averaged:
//!   PWM-period average; switching: every PWM edge and sample instant an event). Its items
//!   are re-exported here (`plant::PlantModel`, `plant::AveragedPlant`, ...).

pub mod adc;
pub mod blade_element;
pub mod body;
pub mod cage;
pub mod contact;
pub mod coupling;
pub mod dampers;
pub mod fidelity;
pub mod force_sensor;
pub mod hold;
pub mod motor;
pub mod trackway;
pub mod wing;

pub use fidelity::*;
