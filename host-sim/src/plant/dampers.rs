//! The two air dampers above and below the chassis (paper: "two air dampers are mounted
//! symmetrically above and below the chassis … generate stabilizing aerodynamic drag
//! forces when the robot is perturbed from the upright orientation", after Fuller et al.
//! 2017), with the wings' induced flow through them.
//!
//! # Geometry
//!
//! Each damper is two crossed vertical sails (normals along body `x` and `y`), each of
//! area `A_s = w h`, centred on the body axis at `z_d` from the centre of mass (body
//! frame; + above).
//!
//! # Force on a sail
//!
//! With `u` the air's velocity relative to the sail centre (body frame) and `n` the sail
//! normal, the normal force is
//!
//! ```text
//! F = ½ ρ C_N A_s |u| (u · n) n
//! ```
//!
//! — the cross-flow drag `½ ρ C_N A_s u_n²` of a plate normal to the flow when `u ∥ n`
//! (`C_N` = 1.17, Hoerner, *Fluid-Dynamic Drag* 1965, a square plate), and a force linear
//! in `u_n` with slope `½ ρ C_N A_s |u|` when the flow runs along the sail: a sail in the
//! downwash `w` resists sideways motion with a damping `½ ρ C_N A_s w`, far more than its
//! own cross-flow drag at the small speeds of a perturbed hover. (The low-aspect-ratio
//! lifting slope `π AR/2` of a 40 × 60 mm sail, 1.05 /rad, is close to the same `C_N` as a
//! slope in `u_n/|u|`, so the one law covers both limits.) Axial skin friction is neglected.
//!
//! # Induced flow (momentum theory)
//!
//! The wings' thrust `T` (period mean, low-passed) drives a downwash through the stroke
//! disk of area `A_d = Φ R²` (two wings sweeping `Φ` peak to peak out to the tip radius `R`,
//! Ellington 1984's actuator disk for flapping wings): `v_i = √(T / (2 ρ A_d))`. Along the
//! axis of a uniformly loaded disk of radius `R_d = √(A_d/π)` the axial induced velocity is
//! `v_i (1 − ζ/√(ζ² + R_d²))` at a height `ζ` above the disk and `v_i (1 + ζ/√(ζ² + R_d²))`
//! at a depth `ζ` below it (the vortex-cylinder model of the actuator disk; far below it tends
//! to the `2 v_i` of the fully developed wake). The flow runs along body `−z` (the thrust
//! axis), through each damper with the factor of its height relative to the stroke plane.

use nalgebra::Vector3;

/// One damper: two crossed sails at one height (SI, body frame).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Damper {
    /// Height of the damper centre above the centre of mass (m; negative below).
    pub z: f64,
    /// Area of one sail `A_s` (m²).
    pub sail_area: f64,
    /// Induced-flow factor: axial downwash at this damper over `v_i` (from its position
    /// relative to the stroke disk, [`Dampers::inflow_factor`]).
    pub inflow: f64,
}

/// The two dampers and the air (SI).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Dampers {
    /// Above the chassis.
    pub upper: Damper,
    /// Below the chassis.
    pub lower: Damper,
    /// Normal-force coefficient `C_N`.
    pub normal_coefficient: f64,
    /// Air density ρ (kg/m³).
    pub air_density: f64,
    /// Stroke disk area `A_d` (m²).
    pub disk_area: f64,
    /// Whether the wings' induced flow runs through the dampers.
    pub induced_flow: bool,
}

impl Dampers {
    /// Axial induced velocity over `v_i` at `zeta` (m) above (+) or below (−) the centre of
    /// a uniformly loaded disk of area `disk_area` (vortex-cylinder model, module doc).
    #[must_use]
    pub fn inflow_factor(zeta: f64, disk_area: f64) -> f64 {
        let rd = (disk_area / std::f64::consts::PI).sqrt();
        1.0 - zeta / (zeta * zeta + rd * rd).sqrt()
    }

    /// Momentum-theory induced velocity `v_i = √(T/(2ρA_d))` at thrust `thrust` (N; 0 for
    /// no or negative thrust, m/s).
    #[must_use]
    pub fn induced_velocity(&self, thrust: f64) -> f64 {
        if thrust > 0.0 && self.disk_area > 0.0 && self.air_density > 0.0 {
            (thrust / (2.0 * self.air_density * self.disk_area)).sqrt()
        } else {
            0.0
        }
    }

    /// Force (body frame, N) and torque about the centre of mass (body frame, N·m) of both
    /// dampers on a body moving at `v` (centre-of-mass velocity, body frame, m/s) and `omega`
    /// (body frame, rad/s), with the wings' induced velocity `v_i` (m/s).
    #[must_use]
    pub fn load(
        &self,
        v: &Vector3<f64>,
        omega: &Vector3<f64>,
        v_i: f64,
    ) -> (Vector3<f64>, Vector3<f64>) {
        let mut f = Vector3::zeros();
        let mut t = Vector3::zeros();
        for d in [&self.upper, &self.lower] {
            let r = Vector3::new(0.0, 0.0, d.z);
            let wind = if self.induced_flow {
                Vector3::new(0.0, 0.0, -d.inflow * v_i)
            } else {
                Vector3::zeros()
            };
            let u = wind - (v + omega.cross(&r));
            let k = 0.5 * self.air_density * self.normal_coefficient * d.sail_area * u.norm();
            // Sails with normals x and y: the force is k (u_x, u_y, 0).
            let fd = Vector3::new(k * u.x, k * u.y, 0.0);
            f += fd;
            t += r.cross(&fd);
        }
        (f, t)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn dampers(induced: bool) -> Dampers {
        let a_d = 0.0147;
        Dampers {
            upper: Damper {
                z: 0.07,
                sail_area: 0.04 * 0.06,
                inflow: Dampers::inflow_factor(0.055, a_d),
            },
            lower: Damper {
                z: -0.07,
                sail_area: 0.04 * 0.06,
                inflow: Dampers::inflow_factor(-0.085, a_d),
            },
            normal_coefficient: 1.17,
            air_density: 1.2,
            disk_area: a_d,
            induced_flow: induced,
        }
    }

    // Vortex-cylinder limits: v_i at the disk, 0 far above, 2 v_i far below.
    #[test]
    fn inflow_factor_limits() {
        assert!((Dampers::inflow_factor(0.0, 0.01) - 1.0).abs() < 1e-15);
        assert!(Dampers::inflow_factor(100.0, 0.01) < 1e-5);
        assert!((Dampers::inflow_factor(-100.0, 0.01) - 2.0).abs() < 1e-5);
    }

    // Momentum theory: T = 2 ρ A v_i² (49 mN over 0.0147 m² gives 1.18 m/s, PHYSICS-NOTES §6's
    // "≈ 1 m/s").
    #[test]
    fn induced_velocity_is_momentum_theory() {
        let d = dampers(true);
        let v = d.induced_velocity(0.049);
        assert!((2.0 * 1.2 * 0.0147 * v * v - 0.049).abs() < 1e-12);
        assert!((v - 1.18).abs() < 0.01, "{v}");
    }

    // Pure cross-flow: a body moving sideways at 1 m/s, no induced flow, feels
    // ½ ρ C_N (2 A_s) u² against the motion; no torque (the two dampers are symmetric).
    #[test]
    fn cross_flow_drag() {
        let d = dampers(false);
        let (f, t) = d.load(&Vector3::new(1.0, 0.0, 0.0), &Vector3::zeros(), 0.0);
        let exact = -0.5 * 1.2 * 1.17 * 2.0 * 0.0024;
        assert!((f.x - exact).abs() < 1e-15, "{}", f.x);
        assert!(f.y.abs() < 1e-18 && t.norm() < 1e-18);
    }

    // In the downwash the sideways force is linear in a small sideways speed, with slope
    // ½ ρ C_N A_s |w| summed over the dampers; a roll rate is resisted (torque opposing ω),
    // more with the induced flow than without (the lower damper sees 1.74 v_i).
    #[test]
    fn downwash_linearises_and_damps() {
        let d = dampers(true);
        let vi = 1.18;
        let eps = 1e-3;
        let (f, _) = d.load(&Vector3::new(eps, 0.0, 0.0), &Vector3::zeros(), vi);
        let slope = 0.5 * 1.2 * 1.17 * 0.0024 * vi * (d.upper.inflow + d.lower.inflow);
        assert!((f.x / (-eps) / slope - 1.0).abs() < 1e-3, "{}", f.x / -eps);
        let w = Vector3::new(0.5, 0.0, 0.0);
        let (_, t_on) = d.load(&Vector3::zeros(), &w, vi);
        let (_, t_off) = dampers(false).load(&Vector3::zeros(), &w, vi);
        assert!(t_on.x < 0.0 && t_off.x < 0.0);
        assert!(t_on.x < 5.0 * t_off.x, "{} vs {}", t_on.x, t_off.x);
    }
}
