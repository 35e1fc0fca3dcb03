//! The free-flight cage of paper Fig. 7E: vertical poles at the vertices of a hexagon, a
//! floor and an open top; wing–pole contact on the wing's swept geometry with the wing's
//! compliance and friction, and body–pole and body–floor contact.
//!
//! World frame: z up, the origin at the cage centre on the floor. The poles are vertical
//! cylinders of radius `a` from the floor (z = 0) to the cage height (its open top).
//!
//! # A pole as a stop in stroke angle
//!
//! A wing is described for one PWM period by its [`WingFrame`] (hinge, stroke axis, the
//! spanwise direction at φ = 0, span range `[r_root, r_tip]`), frozen over the period.
//! Its spar (the straight leading edge, [`crate::plant::blade_element`]) at stroke angle φ
//! is the segment `hinge + s ê(φ)`, `s ∈ [r_root, r_tip]`,
//! `ê(φ) = cos φ ẑ₀ + sin φ (â × ẑ₀)`. A vertical pole at horizontal offset `q` from the
//! hinge is crossed by the spar's horizontal projection at the angle `φ_p` where
//! `ê_h(φ_p) ∥ q`, at the span coordinate `s_c = |q| / |ê_h(φ_p)|` (`= |q|` for a horizontal
//! stroke plane: a pole at distance d from the axis meets the blade at radius d, anywhere
//! on the span, not only at the tip). The pole is in reach if `r_root ≤ s_c < r_tip` and
//! the contact height `z_c = hinge_z + s_c ê_z(φ_p)` is between the floor and the top.
//!
//! Near `φ_p` the contact point moves, per radian of stroke, by `g = s_c ê'(φ_p)·n̂` along
//! the pole's horizontal normal `n̂` (⊥ `q`) and by `t_z = s_c ê'_z(φ_p)` along the pole.
//! The spar (with the pole's and the spar's radii `a_eff`) touches the pole at
//! `φ_s = φ_p − σ asin(a_eff / g)`, `σ = +1` if the wing comes from φ < φ_p (it blocks
//! φ > φ_s), `−1` otherwise: a [`PoleStop`]. The penetration `Δ = σ(φ − φ_s)` is the
//! angle the root has turned past the contact and `y = g Δ` the spar's deflection there.
//! `g` is the exact virtual-work lever of a horizontal normal force, so the stroke torque
//! `σ N g` and the world force `−σ N n̂` at the contact point agree. **Tilted stroke
//! planes (approximation)**: the stop is linearised about `φ_p` (`g`, `t_z` frozen over the
//! contact) and the contact point is taken on the undeflected spar; the pole is vertical,
//! so the passive pitch, which turns the membrane about the spar, never frees the spar from
//! a pole (the leading edge crosses every height of the pole first) and is not a release
//! mechanism here.
//!
//! # The wing's compliance (`cage.wing`)
//!
//! - **rigid**: `N = max(0, k_c y + c_c ẏ_n)` with the local contact stiffness `k_c` and
//!   damping `c_c`: in stroke angle a penalty stop of stiffness `k_c g²` and damping
//!   `c_c g²`, exactly the [`crate::plant::contact::Obstacle`] of Fig. 4 at lever arm `g`
//!   (a unit test checks the identity).
//! - **compliant**: the spar is a cantilever from the root clamp (flexural rigidity
//!   `EI = E π d⁴ / 64`, a solid carbon rod), loaded at the contact, in series with the
//!   local contact: compliance `C(s) = 1/k_c + s³/(3EI)` at arm `s` from the root, so the
//!   stiffness falls with the contact radius toward the tip (`∝ 1/s³`). The spar bends by
//!   `y_b = y · (s³/3EI)/C`; its projected length shortens by `(3/5) y_b²/s` (the
//!   inextensible cantilever's tip-load shape), so the contact point slides outward along
//!   the spar to `s = (L₀ + √(L₀² + (12/5) y_b²))/2` from `L₀ = s_c − r_root`. When it
//!   reaches the tip (`s ≥ r_tip − r_root`) the tip **slips past** the pole: the force
//!   drops to zero and the bending energy is lost to the spar's vibration (booked as work
//!   on the load). At the next period the stop flips to the pole's far side (the wing is
//!   then past it and meets it again on the way back). A contact near the root is stiff
//!   (`k_c` dominates) and never slips: it blocks.
//!   `N = max(0, y/C + c_c (C_c/C) ẏ_n)`: the damper sits in the local contact and sees the
//!   share `C_c/C = (1/k_c)/C` of the approach speed. Small-deflection beam theory is used
//!   up to the slip, also where `y_b` is a sizeable fraction of the arm (docs).
//!
//! # Friction
//!
//! Coulomb friction `μN`, regularised as `tanh(v/v_c)`, opposes the contact's sliding
//! speed `v = |ω| √(s'(y)² g² + t_z²)`: the outward slide of the contact point along a bent
//! spar (`s'` its rate per unit deflection) and the slide along the pole in a tilted stroke
//! plane. Its generalised torque `μN √(…) tanh(…)` (same sign as ω) enters the stroke
//! equation; the force (along the spar outward, along the pole) goes into the reaction.
//! Friction thus makes a tip slip cost more and adds a drag on a glancing contact; it
//! dissipates only (`τ_f ω ≥ 0`).
//!
//! # Reaction on the robot
//!
//! The wing's RK4 ([`crate::plant::wing::Mechanics::rk4_step`], `Load::Poles`) integrates
//! each stop's normal and friction impulses into [`crate::plant::wing::MechEnergy::poles`]
//! ([`PoleImpulses`]) with the method's weights. After a period the flight loop takes the
//! difference over the period ([`PoleImpulses::since`]) and [`PoleStops::reaction`] gives
//! the world impulse the poles put on the robot, its application point and its moment. The
//! stroke torque of the contact is internal to the robot (wing against motor): apply only
//! the reaction's force and moment to the body.
//!
//! # Body contact
//!
//! The body is a capsule along its z axis ([`BodyShape`], PHYSICS-NOTES §6: 200 mm tall,
//! dampers 40 mm wide) with the same penalty law against the poles (horizontal normal) and
//! the floor (its two end spheres), and Coulomb friction opposing the contact point's
//! sliding velocity ([`Cage::body_contact`]).
//!
//! Numbers and their sources: docs/freeflight.md, "Cage and wing–pole contact".

use std::f64::consts::{FRAC_PI_2, PI};

use nalgebra::{Isometry3, Point3, Unit, Vector3};

/// The most poles one wing can be against in one period (fixed capacity, no allocation).
/// With the default 95 mm cage and 77.5 mm wing reach at most two vertex poles are in a
/// wing's reach at once.
pub const MAX_STOPS: usize = 4;

/// Shortening of an end-loaded cantilever's projected length over `y²/L` (3/5: the
/// integral of `½ y'²` over the cubic deflection shape).
pub const SHORTENING: f64 = 0.6;

/// Beyond this angle (rad) from a pole's crossing angle the wing cannot be bent against
/// it: its side is taken from the geometry again, not from the previous period.
pub const SIDE_MEMORY_RAD: f64 = FRAC_PI_2;

/// Penalty contact law with Coulomb friction (SI).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ContactLaw {
    /// Local contact stiffness `k_c` (N/m).
    pub stiffness: f64,
    /// Local contact damping `c_c` (N·s/m).
    pub damping: f64,
    /// Coulomb friction coefficient μ.
    pub friction: f64,
    /// Sliding speed `v_c` of the `tanh` regularisation (m/s).
    pub slide_speed: f64,
}

/// How a wing yields to a pole.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub enum WingYield {
    /// A rigid wing: the pole is a stiff penalty stop.
    #[default]
    Rigid,
    /// A bending spar.
    Compliant {
        /// Flexural rigidity `EI` of the spar (N·m²).
        rigidity: f64,
    },
}

/// A wing's stroke geometry for one period (world frame, frozen over the period).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WingFrame {
    /// Point on the stroke axis the span is measured from (m).
    pub hinge: Point3<f64>,
    /// Stroke axis; φ is right-handed about it.
    pub axis: Unit<Vector3<f64>>,
    /// Spanwise direction at φ = 0 (⊥ `axis`).
    pub zero: Unit<Vector3<f64>>,
    /// Span coordinate of the wing root (m).
    pub r_root: f64,
    /// Span coordinate of the wing tip (m).
    pub r_tip: f64,
}

impl WingFrame {
    /// The frame of a wing mounted on a body at `pose` (body → world): `hinge`, `axis` and
    /// `zero` in the body frame, span `[r_root, r_tip]` (m).
    #[must_use]
    pub fn from_body(
        pose: &Isometry3<f64>,
        hinge: &Point3<f64>,
        axis: &Unit<Vector3<f64>>,
        zero: &Unit<Vector3<f64>>,
        r_root: f64,
        r_tip: f64,
    ) -> WingFrame {
        WingFrame {
            hinge: pose * hinge,
            axis: pose.rotation * *axis,
            zero: pose.rotation * *zero,
            r_root,
            r_tip,
        }
    }

    /// Spanwise direction `ê(φ) = cos φ ẑ₀ + sin φ (â × ẑ₀)`.
    #[must_use]
    pub fn span_dir(&self, phi: f64) -> Vector3<f64> {
        let y = self.axis.cross(&self.zero);
        self.zero.into_inner() * phi.cos() + y * phi.sin()
    }

    /// `dê/dφ`.
    #[must_use]
    pub fn span_rate(&self, phi: f64) -> Vector3<f64> {
        let y = self.axis.cross(&self.zero);
        -self.zero.into_inner() * phi.sin() + y * phi.cos()
    }
}

/// One pole as a stroke-angle stop for one period (see the module docs).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PoleStop {
    /// Index of the pole in the cage.
    pub pole: usize,
    /// Angle `φ_p` where the spar's projection crosses the pole's axis (rad).
    pub centre: f64,
    /// Contact angle `φ_s` (rad).
    pub angle: f64,
    /// `+1`: blocks φ > φ_s; `−1`: blocks φ < φ_s.
    pub side: f64,
    /// Span coordinate `s_c` of the contact (m).
    pub radius: f64,
    /// Normal displacement of the contact per radian, `g` (m/rad).
    pub lever: f64,
    /// Slide along the pole per radian, `t_z` (m/rad).
    pub vertical: f64,
    /// Arm from the root clamp, `L₀ = s_c − r_root` (m).
    pub root_arm: f64,
    /// Blade length root to tip, `r_tip − r_root` (m).
    pub blade: f64,
    /// `asin(a_eff/g)`, half the pole's angular width (rad).
    pub half_width: f64,
    /// Contact point on the pole (world, m).
    pub point: Point3<f64>,
    /// Pole normal `n̂` (horizontal, the direction +φ moves the contact point).
    pub normal: Vector3<f64>,
    /// Horizontal direction from the hinge to the pole (outward along the spar).
    pub outward: Vector3<f64>,
}

impl Default for PoleStop {
    fn default() -> PoleStop {
        PoleStop {
            pole: 0,
            centre: 0.0,
            angle: 0.0,
            side: 1.0,
            radius: 0.0,
            lever: 0.0,
            vertical: 0.0,
            root_arm: 0.0,
            blade: 0.0,
            half_width: 0.0,
            point: Point3::origin(),
            normal: Vector3::zeros(),
            outward: Vector3::zeros(),
        }
    }
}

/// A stop's force at `(φ, ω)`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StopForce {
    /// Normal force on the wing (N, ≥ 0), along `−σ n̂`.
    pub normal: f64,
    /// Friction on the wing along the spar, outward (N).
    pub outward: f64,
    /// Friction on the wing along the pole, up (N).
    pub vertical: f64,
    /// Torque on the stroke equation's left-hand side (N·m).
    pub torque: f64,
}

/// The stops of one wing for one period: fixed capacity [`MAX_STOPS`].
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PoleStops {
    stops: [PoleStop; MAX_STOPS],
    len: usize,
    /// The contact law.
    pub law: ContactLaw,
    /// The wing's compliance.
    pub wing: WingYield,
}

/// Impulses of each stop's forces on the wing (N·s), slot by slot of the [`PoleStops`].
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PoleImpulses {
    /// `∫ N dt`.
    pub normal: [f64; MAX_STOPS],
    /// `∫ f_outward dt`.
    pub outward: [f64; MAX_STOPS],
    /// `∫ f_vertical dt`.
    pub vertical: [f64; MAX_STOPS],
}

impl PoleImpulses {
    /// `self − earlier`: the impulses accumulated since `earlier`.
    #[must_use]
    pub fn since(&self, earlier: &PoleImpulses) -> PoleImpulses {
        let mut d = *self;
        for i in 0..MAX_STOPS {
            d.normal[i] -= earlier.normal[i];
            d.outward[i] -= earlier.outward[i];
            d.vertical[i] -= earlier.vertical[i];
        }
        d
    }

    /// Adds `w × f` for the stop in slot `i`.
    #[inline]
    pub fn add(&mut self, i: usize, w: f64, f: &StopForce) {
        self.normal[i] += w * f.normal;
        self.outward[i] += w * f.outward;
        self.vertical[i] += w * f.vertical;
    }
}

/// The poles' impulse on the robot over a period.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PoleReaction {
    /// Normal part (world, N·s).
    pub normal: Vector3<f64>,
    /// Friction part (world, N·s).
    pub friction: Vector3<f64>,
    /// Application point: the impulse-weighted mean of the contact points (exact for one
    /// contact; use [`Self::moment_about`] for the moment).
    pub point: Point3<f64>,
    /// Angular impulse about the world origin (N·m·s).
    pub moment_origin: Vector3<f64>,
}

impl PoleReaction {
    /// Total impulse (N·s).
    #[must_use]
    pub fn impulse(&self) -> Vector3<f64> {
        self.normal + self.friction
    }

    /// Angular impulse about `c` (N·m·s), e.g. the centre of mass.
    #[must_use]
    pub fn moment_about(&self, c: &Point3<f64>) -> Vector3<f64> {
        self.moment_origin - c.coords.cross(&self.impulse())
    }
}

impl PoleStops {
    /// No stops, with this law and wing.
    #[must_use]
    pub fn empty(law: ContactLaw, wing: WingYield) -> PoleStops {
        PoleStops {
            stops: [PoleStop::default(); MAX_STOPS],
            len: 0,
            law,
            wing,
        }
    }

    /// The stops in use.
    #[must_use]
    pub fn stops(&self) -> &[PoleStop] {
        &self.stops[..self.len]
    }

    /// Adds a stop; `false` (and nothing added) when full.
    pub fn push(&mut self, s: PoleStop) -> bool {
        if self.len == MAX_STOPS {
            return false;
        }
        self.stops[self.len] = s;
        self.len += 1;
        true
    }

    /// Where the contact point sits on the spar, as the arm `s` from the root, at
    /// deflection `y` (m), and the compliance `C` (m/N) there: `None` once the tip has
    /// slipped past (compliant wing).
    #[inline]
    fn arm_and_compliance(&self, st: &PoleStop, y: f64) -> Option<(f64, f64, f64)> {
        let cc = 1.0 / self.law.stiffness;
        match self.wing {
            WingYield::Rigid => Some((st.root_arm, cc, 0.0)),
            WingYield::Compliant { rigidity } => {
                let l0 = st.root_arm;
                let bend = |s: f64| s * s * s / (3.0 * rigidity);
                let c0 = cc + bend(l0);
                let yb0 = y * bend(l0) / c0;
                let s = 0.5 * (l0 + (l0 * l0 + 4.0 * SHORTENING * yb0 * yb0).sqrt());
                if s >= st.blade {
                    return None;
                }
                let cb = bend(s);
                let c = cc + cb;
                let yb = y * cb / c;
                // ds/dy = ds/dy_b · dy_b/dy.
                let ds_dy =
                    2.0 * SHORTENING * yb / (l0 * l0 + 4.0 * SHORTENING * yb * yb).sqrt() * cb / c;
                Some((s, c, ds_dy))
            }
        }
    }

    /// Whether the wing at `phi` has slipped past stop `st` (compliant wing, tip beyond
    /// the pole).
    #[must_use]
    pub fn slipped(&self, st: &PoleStop, phi: f64) -> bool {
        let pen = st.side * (phi - st.angle);
        pen > 0.0 && self.arm_and_compliance(st, st.lever * pen).is_none()
    }

    /// The force of stop `st` at `(φ, ω)` (see the module docs).
    #[inline]
    #[must_use]
    pub fn stop_force(&self, st: &PoleStop, phi: f64, omega: f64) -> StopForce {
        let pen = st.side * (phi - st.angle);
        if pen <= 0.0 {
            return StopForce::default();
        }
        let y = st.lever * pen;
        let Some((_, c, ds_dy)) = self.arm_and_compliance(st, y) else {
            return StopForce::default();
        };
        let cc = 1.0 / self.law.stiffness;
        let vn = st.lever * st.side * omega;
        let n = (y / c + self.law.damping * (cc / c) * vn).max(0.0);
        let slide = ds_dy * st.lever;
        let rate = slide.hypot(st.vertical);
        if n == 0.0 || self.law.friction == 0.0 || rate == 0.0 {
            return StopForce {
                normal: n,
                torque: st.side * n * st.lever,
                ..StopForce::default()
            };
        }
        // Friction, signed with ω, opposing the sliding (module docs).
        let f = self.law.friction * n * (rate * omega / self.law.slide_speed).tanh();
        StopForce {
            normal: n,
            outward: f * st.side * slide / rate,
            vertical: -f * st.vertical / rate,
            torque: st.side * n * st.lever + f * rate,
        }
    }

    /// Sum of the stops' torques on the left-hand side (N·m).
    #[inline]
    #[must_use]
    pub fn torque(&self, phi: f64, omega: f64) -> f64 {
        let mut t = 0.0;
        for st in self.stops() {
            t += self.stop_force(st, phi, omega).torque;
        }
        t
    }

    /// Whether `phi` is within `margin` rad of a contact (finer steps).
    #[inline]
    #[must_use]
    pub fn near(&self, phi: f64, margin: f64) -> bool {
        self.stops()
            .iter()
            .any(|st| st.side * (phi - st.angle) > -margin && (phi - st.centre).abs() < PI)
    }

    /// Upper bounds on the stops' angular stiffness and damping (the rigid limit `k_c g²`,
    /// `c_c g²`; the compliant wing is softer), for the RK4 step bound.
    #[must_use]
    pub fn stiffness_damping_bound(&self) -> (f64, f64) {
        let mut k: f64 = 0.0;
        let mut c: f64 = 0.0;
        for st in self.stops() {
            let g2 = st.lever * st.lever;
            k += self.law.stiffness * g2;
            c += self.law.damping * g2;
        }
        (k, c)
    }

    /// The poles' impulse on the robot from the impulses `j` accumulated over a period
    /// (slot by slot, [`PoleImpulses::since`]).
    #[must_use]
    pub fn reaction(&self, j: &PoleImpulses) -> PoleReaction {
        let mut normal = Vector3::zeros();
        let mut friction = Vector3::zeros();
        let mut moment = Vector3::zeros();
        let mut wsum = 0.0;
        let mut psum = Vector3::zeros();
        for (i, st) in self.stops().iter().enumerate() {
            let fnrm = -st.side * j.normal[i] * st.normal;
            let ffr = j.outward[i] * st.outward + j.vertical[i] * Vector3::z();
            normal += fnrm;
            friction += ffr;
            moment += st.point.coords.cross(&(fnrm + ffr));
            let w = (fnrm + ffr).norm();
            wsum += w;
            psum += w * st.point.coords;
        }
        let point = if wsum > 0.0 {
            Point3::from(psum / wsum)
        } else {
            Point3::origin()
        };
        PoleReaction {
            normal,
            friction,
            point,
            moment_origin: moment,
        }
    }
}

/// The body as a capsule along its z axis (body frame, SI).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BodyShape {
    /// Capsule radius (m).
    pub radius: f64,
    /// Axis from the CoM down to the bottom centre (m).
    pub below: f64,
    /// Axis from the CoM up to the top centre (m).
    pub above: f64,
}

/// The cage: vertical poles, floor at z = 0, open top (SI).
#[derive(Clone, Debug, PartialEq)]
pub struct Cage {
    /// Pole axes (x, y) in the world (m), counter-clockwise.
    pub poles: Vec<[f64; 2]>,
    /// Pole radius `a` (m).
    pub pole_radius: f64,
    /// Pole height = the open top (m).
    pub height: f64,
    /// Spar radius added to the pole's for the wing's contact (m).
    pub spar_radius: f64,
    /// Contact law of wing and body.
    pub law: ContactLaw,
    /// The wing's compliance.
    pub wing: WingYield,
}

/// `x` wrapped to `(−π, π]`.
#[inline]
fn wrap_pi(x: f64) -> f64 {
    let y = (x + PI).rem_euclid(2.0 * PI) - PI;
    if y == -PI {
        PI
    } else {
        y
    }
}

/// 2-D cross product `u × v`.
#[inline]
fn cross2(u: [f64; 2], v: [f64; 2]) -> f64 {
    u[0] * v[1] - u[1] * v[0]
}

impl Cage {
    /// A hexagonal cage: poles at the vertices of a regular hexagon of face-to-face
    /// distance `spacing` centred on the origin (circumradius `spacing/√3`), the first at
    /// azimuth `yaw` from the x axis, counter-clockwise.
    #[must_use]
    pub fn hexagon(
        spacing: f64,
        yaw: f64,
        pole_radius: f64,
        height: f64,
        spar_radius: f64,
        law: ContactLaw,
        wing: WingYield,
    ) -> Cage {
        let r = spacing / 3f64.sqrt();
        let poles = (0..6)
            .map(|k| {
                let a = yaw + f64::from(k) * PI / 3.0;
                [r * a.cos(), r * a.sin()]
            })
            .collect();
        Cage {
            poles,
            pole_radius,
            height,
            spar_radius,
            law,
            wing,
        }
    }

    /// The open top's height (m).
    #[must_use]
    pub fn top(&self) -> f64 {
        self.height
    }

    /// Whether the horizontal position of `p` is inside the polygon of the pole axes
    /// (needs ≥ 3 poles, counter-clockwise; `true` for fewer: no enclosure).
    #[must_use]
    pub fn inside(&self, p: &Point3<f64>) -> bool {
        let n = self.poles.len();
        if n < 3 {
            return true;
        }
        (0..n).all(|i| {
            let a = self.poles[i];
            let b = self.poles[(i + 1) % n];
            cross2([b[0] - a[0], b[1] - a[1]], [p.x - a[0], p.y - a[1]]) >= 0.0
        })
    }

    /// Whether `p` (the body's CoM) has left the cage sideways, below its top.
    #[must_use]
    pub fn escaped(&self, p: &Point3<f64>) -> bool {
        p.z < self.height && !self.inside(p)
    }

    /// The stops the wing `w` at stroke angle `phi` meets this period (module docs). Each
    /// pole's side (which way the wing comes from) is kept from `prev` (the last period's
    /// stops of the same wing; [`PoleStops::empty`] at the start) while the wing is within
    /// [`SIDE_MEMORY_RAD`] of it, and flips once the wing has slipped past it; otherwise it
    /// follows from where the wing is. At most [`MAX_STOPS`] poles, the nearest in angle.
    #[must_use]
    pub fn wing_stops(&self, w: &WingFrame, phi: f64, prev: &PoleStops) -> PoleStops {
        let mut out = PoleStops::empty(self.law, self.wing);
        let y = w.axis.cross(&w.zero);
        let a2 = [w.zero.x, w.zero.y];
        let b2 = [y.x, y.y];
        let a_eff = self.pole_radius + self.spar_radius;
        for (i, p) in self.poles.iter().enumerate() {
            let q = [p[0] - w.hinge.x, p[1] - w.hinge.y];
            let d = q[0].hypot(q[1]);
            if d <= 0.0 || d > w.r_tip {
                continue;
            }
            let mut c = (-cross2(a2, q)).atan2(cross2(b2, q));
            let e = w.span_dir(c);
            if e.x * q[0] + e.y * q[1] < 0.0 {
                c += PI;
            }
            let centre = phi + wrap_pi(c - phi);
            let e = w.span_dir(centre);
            let eh = e.x.hypot(e.y);
            if eh < 1e-9 {
                continue;
            }
            let s_c = d / eh;
            if s_c < w.r_root || s_c >= w.r_tip {
                continue;
            }
            let z_c = w.hinge.z + s_c * e.z;
            if !(0.0..=self.height).contains(&z_c) {
                continue;
            }
            let out_dir = Vector3::new(q[0] / d, q[1] / d, 0.0);
            let de = w.span_rate(centre);
            let deh = Vector3::new(de.x, de.y, 0.0);
            let nrm = deh - out_dir * deh.dot(&out_dir);
            let nn = nrm.norm();
            if nn < 1e-12 {
                continue;
            }
            let normal = nrm / nn;
            let lever = s_c * de.dot(&normal);
            if lever <= 1e-9 {
                continue;
            }
            let half_width = (a_eff / lever).min(1.0).asin();
            let mut st = PoleStop {
                pole: i,
                centre,
                angle: 0.0,
                side: if phi < centre { 1.0 } else { -1.0 },
                radius: s_c,
                lever,
                vertical: s_c * de.z,
                root_arm: s_c - w.r_root,
                blade: w.r_tip - w.r_root,
                half_width,
                point: Point3::new(p[0], p[1], z_c),
                normal,
                outward: out_dir,
            };
            if (phi - centre).abs() < SIDE_MEMORY_RAD {
                if let Some(old) = prev.stops().iter().find(|o| o.pole == i) {
                    st.side = old.side;
                }
            }
            st.angle = centre - st.side * half_width;
            if out.slipped(&st, phi) && st.side * (phi - centre) > half_width {
                st.side = -st.side;
                st.angle = centre - st.side * half_width;
            }
            if !out.push(st) {
                // Full: replace the farthest in angle if this one is nearer.
                let (far, dist) = out
                    .stops()
                    .iter()
                    .enumerate()
                    .map(|(k, o)| (k, (o.centre - phi).abs()))
                    .fold((0, 0.0), |m, x| if x.1 > m.1 { x } else { m });
                if (centre - phi).abs() < dist {
                    out.stops[far] = st;
                }
            }
        }
        out
    }

    /// Body contact force and torque about the CoM (world, N and N·m) for the body at
    /// `pose` (body → world, the CoM at the translation) moving at `v` (CoM velocity) and
    /// `w` (angular velocity, world), shaped `body`: penalty contact with the poles and the
    /// floor and Coulomb friction (module docs).
    #[must_use]
    pub fn body_contact(
        &self,
        pose: &Isometry3<f64>,
        v: &Vector3<f64>,
        w: &Vector3<f64>,
        body: &BodyShape,
    ) -> (Vector3<f64>, Vector3<f64>) {
        let com = Point3::from(pose.translation.vector);
        let zb = pose.rotation * Vector3::z();
        let a = com - zb * body.below;
        let b = com + zb * body.above;
        let ab = b - a;
        let mut force = Vector3::zeros();
        let mut torque = Vector3::zeros();
        let mut touch = |x: Point3<f64>, n: Vector3<f64>, pen: f64| {
            let arm = x - com;
            let vc = v + w.cross(&arm);
            let vn = vc.dot(&n);
            let fnrm = (self.law.stiffness * pen - self.law.damping * vn).max(0.0);
            let vt = vc - n * vn;
            let vtn = vt.norm();
            let mut f = n * fnrm;
            if vtn > 0.0 && self.law.friction > 0.0 {
                f -= vt / vtn * (self.law.friction * fnrm * (vtn / self.law.slide_speed).tanh());
            }
            force += f;
            torque += arm.cross(&f);
        };
        let dxy2 = ab.x * ab.x + ab.y * ab.y;
        for p in &self.poles {
            let t = if dxy2 > 1e-18 {
                (-((a.x - p[0]) * ab.x + (a.y - p[1]) * ab.y) / dxy2).clamp(0.0, 1.0)
            } else {
                0.5
            };
            let c = a + ab * t;
            if !(0.0..=self.height).contains(&c.z) {
                continue;
            }
            let h = Vector3::new(c.x - p[0], c.y - p[1], 0.0);
            let dist = h.norm();
            let pen = self.pole_radius + body.radius - dist;
            if pen > 0.0 && dist > 0.0 {
                let n = h / dist;
                touch(c - n * body.radius, n, pen);
            }
        }
        for end in [a, b] {
            let pen = body.radius - end.z;
            if pen > 0.0 {
                touch(end - Vector3::z() * body.radius, Vector3::z(), pen);
            }
        }
        (force, torque)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plant::contact::Obstacle;
    use crate::plant::wing::{Load, MechEnergy, MechState, Mechanics};

    fn law(friction: f64) -> ContactLaw {
        ContactLaw {
            stiffness: 4e4,
            damping: 10.0,
            friction,
            slide_speed: 0.01,
        }
    }

    fn flat_frame(hinge: Point3<f64>) -> WingFrame {
        WingFrame {
            hinge,
            axis: Vector3::z_axis(),
            zero: Vector3::x_axis(),
            r_root: 0.0075,
            r_tip: 0.0775,
        }
    }

    fn one_pole(x: f64, y: f64, wing: WingYield, friction: f64) -> Cage {
        Cage {
            poles: vec![[x, y]],
            pole_radius: 0.0015,
            height: 0.3,
            spar_radius: 0.00045,
            law: law(friction),
            wing,
        }
    }

    fn mech(load: Load) -> Mechanics {
        Mechanics {
            inertia: 1141e-9,
            stiffness: 0.0,
            drag: 0.0,
            viscous: 0.0,
            coulomb: 0.0,
            stop_angle: 3.0,
            stop_stiffness: 0.0,
            stop_damping: 0.0,
            load,
            aero: Default::default(),
            hold: None,
        }
    }

    const EI: f64 = 110e9 * PI * 0.9e-3 * 0.9e-3 * 0.9e-3 * 0.9e-3 / 64.0;

    // Hexagon: six poles on the circumradius spacing/√3, adjacent poles one circumradius
    // apart, opposite faces `spacing` apart (independent: the apothem of a regular hexagon
    // is R cos 30°); the centre is inside, a point beyond a face outside.
    #[test]
    fn hexagon_geometry() {
        let c = Cage::hexagon(0.095, 0.0, 0.0015, 0.3, 0.0, law(0.3), WingYield::Rigid);
        assert_eq!(c.poles.len(), 6);
        let r = 0.095 / 3f64.sqrt();
        for (i, p) in c.poles.iter().enumerate() {
            assert!((p[0].hypot(p[1]) - r).abs() < 1e-12);
            let q = c.poles[(i + 1) % 6];
            assert!(((p[0] - q[0]).hypot(p[1] - q[1]) - r).abs() < 1e-12);
        }
        // Face between poles 0 and 1: its midpoint at the apothem R cos 30° = 47.5 mm.
        let m = [
            0.5 * (c.poles[0][0] + c.poles[1][0]),
            0.5 * (c.poles[0][1] + c.poles[1][1]),
        ];
        assert!((2.0 * m[0].hypot(m[1]) - 0.095).abs() < 1e-12);
        assert!(c.inside(&Point3::new(0.0, 0.0, 0.1)));
        let out = Point3::new(m[0] * 1.01, m[1] * 1.01, 0.1);
        assert!(!c.inside(&out) && c.escaped(&out));
        assert!(!c.escaped(&Point3::new(m[0] * 1.01, m[1] * 1.01, 0.31)));
    }

    // A horizontal stroke plane: a pole at distance d, azimuth β from the hinge gives the
    // contact angle β − asin(a_eff/d) at span radius d and lever d, by plain trigonometry
    // (the spar's line tangent to the circle of radius a_eff about the pole); tilted about
    // x by 20°, the crossing angle follows from intersecting the tilted plane's
    // horizontal projection with the ray to the pole (independent computation below).
    #[test]
    fn stop_angle_matches_trigonometry() {
        let beta: f64 = 0.4;
        let d = 0.05;
        let c = one_pole(d * beta.cos(), d * beta.sin(), WingYield::Rigid, 0.0);
        let w = flat_frame(Point3::new(0.0, 0.0, 0.1));
        let s = c.wing_stops(&w, 0.0, &PoleStops::empty(c.law, c.wing));
        assert_eq!(s.stops().len(), 1);
        let st = s.stops()[0];
        let a_eff: f64 = 0.0015 + 0.00045;
        assert!((st.angle - (beta - (a_eff / d).asin())).abs() < 1e-12);
        assert!((st.radius - d).abs() < 1e-12 && (st.lever - d).abs() < 1e-12);
        assert_eq!(st.side, 1.0);
        // From the other side of the pole the wing is stopped on the far face.
        let s2 = c.wing_stops(&w, 1.0, &PoleStops::empty(c.law, c.wing));
        assert!((s2.stops()[0].angle - (beta + (a_eff / d).asin())).abs() < 1e-12);
        assert_eq!(s2.stops()[0].side, -1.0);
        // Tilted plane: axis = Rx(20°) ẑ, zero = x̂. ê(φ) = (cos φ, sin φ cos 20°, sin φ sin 20°);
        // its horizontal direction has azimuth atan(tan φ cos 20°) = β ⇒ φ_p = atan(tan β / cos 20°).
        let t = 20f64.to_radians();
        let wt = WingFrame {
            axis: Unit::new_normalize(Vector3::new(0.0, -t.sin(), t.cos())),
            ..w
        };
        let st = c
            .wing_stops(&wt, 0.0, &PoleStops::empty(c.law, c.wing))
            .stops()[0];
        let phi_p = (beta.tan() / t.cos()).atan();
        assert!(
            (st.centre - phi_p).abs() < 1e-12,
            "{} vs {phi_p}",
            st.centre
        );
        let horiz = (phi_p.cos().powi(2) + (phi_p.sin() * t.cos()).powi(2)).sqrt();
        assert!((st.radius - d / horiz).abs() < 1e-12);
        assert!((st.point.z - (0.1 + st.radius * phi_p.sin() * t.sin())).abs() < 1e-12);
        // Out of reach: beyond the tip, inside the root, above the top.
        let far = one_pole(0.08, 0.0, WingYield::Rigid, 0.0);
        assert!(far.wing_stops(&w, 0.0, &s).stops().is_empty());
        let near = one_pole(0.005, 0.0, WingYield::Rigid, 0.0);
        assert!(near.wing_stops(&w, 0.0, &s).stops().is_empty());
        let high = flat_frame(Point3::new(0.0, 0.0, 0.31));
        assert!(c.wing_stops(&high, 0.0, &s).stops().is_empty());
    }

    // Rigid limit: the pole's stroke torque is exactly Fig. 4's obstacle with stiffness
    // k_c g² and damping c_c g² at the contact angle (plant/contact.rs, an independent
    // implementation), over a sweep of (φ, ω).
    #[test]
    fn rigid_pole_is_the_obstacle() {
        let c = one_pole(
            0.05 * 0.3f64.cos(),
            0.05 * 0.3f64.sin(),
            WingYield::Rigid,
            0.3,
        );
        let w = flat_frame(Point3::new(0.0, 0.0, 0.1));
        let s = c.wing_stops(&w, 0.0, &PoleStops::empty(c.law, c.wing));
        let st = s.stops()[0];
        let o = Obstacle {
            angle: st.angle,
            stiffness: 4e4 * 0.05 * 0.05,
            damping: 10.0 * 0.05 * 0.05,
        };
        for i in 0..200 {
            let phi = 0.2 + 0.001 * f64::from(i);
            for omega in [-80.0, -3.0, 0.0, 5.0, 90.0] {
                let (a, b) = (s.torque(phi, omega), o.torque(phi, omega));
                assert!(
                    (a - b).abs() <= 1e-12 * b.abs().max(1e-9),
                    "{phi} {omega}: {a} vs {b}"
                );
            }
        }
    }

    // Compliance: the spar's stiffness falls with the contact radius toward the tip (the
    // angular stiffness g²/C at small deflection equals the series law 1/(1/k_c + L₀³/3EI)·d²
    // computed here), a root contact is stiffer than a tip contact (> 10×), and only
    // a tip contact slips: at the slip deflection the contact arm reaches the blade length,
    // √((ℓ² − L₀²)/ (3/5))/… by the geometric relation s(L₀, y_b) = ℓ solved here.
    #[test]
    fn compliance_falls_toward_the_tip_and_the_tip_slips() {
        let wing = WingYield::Compliant { rigidity: EI };
        let w = flat_frame(Point3::new(0.0, 0.0, 0.1));
        let k_small = |d: f64| {
            let c = one_pole(d, 0.0, wing, 0.0);
            let s = c.wing_stops(&w, -0.5, &PoleStops::empty(c.law, c.wing));
            let st = s.stops()[0];
            let dphi = 1e-6;
            (s.torque(st.angle + dphi, 0.0) / dphi, st)
        };
        let (k_root, st_root) = k_small(0.012);
        let (k_tip, st_tip) = k_small(0.075);
        for (k, st) in [(k_root, st_root), (k_tip, st_tip)] {
            let l0 = st.root_arm;
            let expect = st.lever * st.lever / (1.0 / 4e4 + l0 * l0 * l0 / (3.0 * EI));
            assert!((k - expect).abs() < 1e-4 * expect, "{k} vs {expect}");
        }
        // 12 mm vs 75 mm from the axis: 4.3 vs 0.19 N·m/rad with the default spar.
        assert!(k_root > 10.0 * k_tip, "{k_root} vs {k_tip}");
        // Tip: slip at s = ℓ ⇔ (2ℓ − L₀)² = L₀² + (12/5) y_b² ⇒ y_b,slip.
        let c = one_pole(0.075, 0.0, wing, 0.0);
        let s = c.wing_stops(&w, -0.5, &PoleStops::empty(c.law, c.wing));
        let st = s.stops()[0];
        let (l0, l) = (st.root_arm, st.blade);
        let yb_slip = (((2.0 * l - l0).powi(2) - l0 * l0) / (4.0 * SHORTENING)).sqrt();
        // y = y_b · C/C_b at the initial arm L₀ (the estimate the model slips on).
        let cb0 = l0.powi(3) / (3.0 * EI);
        let y_slip = yb_slip * (1.0 / 4e4 + cb0) / cb0;
        let pen_slip = y_slip / st.lever;
        assert!(!s.slipped(&st, st.angle + 0.99 * pen_slip));
        assert!(s.slipped(&st, st.angle + 1.01 * pen_slip));
        assert!(s.torque(st.angle + 0.99 * pen_slip, 0.0) > 0.0);
        assert_eq!(s.torque(st.angle + 1.01 * pen_slip, 0.0), 0.0);
        // A root contact does not slip within a full stroke's worth of angle.
        let c = one_pole(0.012, 0.0, wing, 0.0);
        let s = c.wing_stops(&w, -0.5, &PoleStops::empty(c.law, c.wing));
        assert!(!s.slipped(&s.stops()[0], s.stops()[0].angle + 1.5));
    }

    fn run_contact(cage: &Cage, omega0: f64, steps: usize) -> (MechState, MechEnergy, Mechanics) {
        let w = flat_frame(Point3::new(0.0, 0.0, 0.1));
        let mut prev = PoleStops::empty(cage.law, cage.wing);
        let mut s = MechState {
            phi: 0.0,
            omega: omega0,
        };
        let mut e = MechEnergy::default();
        let mut m = mech(Load::Free);
        // One "period" = 100 steps of 5 µs: the stops are rebuilt each period.
        for k in 0..steps {
            if k % 100 == 0 {
                prev = cage.wing_stops(&w, s.phi, &prev);
                m.load = Load::Poles {
                    stops: prev,
                    strings: None,
                };
            }
            m.rk4_step(&mut s, &mut e, 5e-6, |_, _| 0.0);
        }
        (s, e, m)
    }

    // Energy: a free wing (no spring, no motor) hitting a pole loses exactly the work the
    // ledger books on the load (kinetic energy before − after, 1e-6 relative), and never
    // gains: the undamped, frictionless compliant spar returns the wing with at most its
    // incoming energy (elastic rebound), damping and friction only take energy away.
    #[test]
    fn contact_never_gains_energy() {
        let wing = WingYield::Compliant { rigidity: EI };
        for (damping, friction) in [(0.0, 0.0), (10.0, 0.0), (10.0, 0.5)] {
            let mut c = one_pole(0.03 * 0.3f64.cos(), 0.03 * 0.3f64.sin(), wing, friction);
            c.law.damping = damping;
            let (s, e, m) = run_contact(&c, 60.0, 8000);
            assert!(s.omega < 0.0, "rebounds");
            let lost = 0.5 * m.inertia * (60.0f64.powi(2) - s.omega.powi(2));
            assert!(lost > -1e-9 * 0.5 * m.inertia * 3600.0, "gain {lost}");
            assert!((e.load - lost).abs() < 1e-6 * 0.5 * m.inertia * 3600.0);
            if damping == 0.0 {
                assert!(
                    lost.abs() < 1e-6 * 0.5 * m.inertia * 3600.0,
                    "elastic: {lost}"
                );
            }
        }
        // Tip slip: the wing passes the pole and keeps the energy the bent spar did not
        // take; the lost energy is positive and booked.
        let c = one_pole(0.075, 0.0, wing, 0.0);
        let w = flat_frame(Point3::new(0.0, 0.0, 0.1));
        let mut prev = PoleStops::empty(c.law, c.wing);
        let mut s = MechState {
            phi: -0.3,
            omega: 150.0,
        };
        let mut e = MechEnergy::default();
        let mut m = mech(Load::Free);
        for k in 0..4000 {
            if k % 100 == 0 {
                prev = c.wing_stops(&w, s.phi, &prev);
                m.load = Load::Poles {
                    stops: prev,
                    strings: None,
                };
            }
            m.rk4_step(&mut s, &mut e, 5e-6, |_, _| 0.0);
        }
        assert!(s.phi > 0.3 && s.omega > 0.0, "slipped past: {s:?}");
        assert_eq!(
            prev.stops()[0].side,
            -1.0,
            "the stop flipped to the far side"
        );
        let lost = 0.5 * m.inertia * (150.0f64.powi(2) - s.omega.powi(2));
        assert!(lost > 0.0 && (e.load - lost).abs() < 1e-6 * 0.5 * m.inertia * 22500.0);
    }

    // Friction: on a tilted stroke plane the contact slides along the pole; friction on
    // the wing opposes that slide (its vertical force has the sign of −t_z ω), its stroke
    // torque has the sign of ω (dissipates), and the reaction on the robot is the force
    // on the wing: normal −σ N n̂ plus friction, with the moment of the contact point.
    #[test]
    fn friction_opposes_sliding_and_reaction_is_consistent() {
        let t = 20f64.to_radians();
        let w = WingFrame {
            axis: Unit::new_normalize(Vector3::new(0.0, -t.sin(), t.cos())),
            ..flat_frame(Point3::new(0.0, 0.0, 0.1))
        };
        let c = one_pole(
            0.05 * 0.4f64.cos(),
            0.05 * 0.4f64.sin(),
            WingYield::Rigid,
            0.4,
        );
        let s = c.wing_stops(&w, 0.0, &PoleStops::empty(c.law, c.wing));
        let st = s.stops()[0];
        assert!(st.vertical > 0.0, "the tilted spar rises as φ grows here");
        let phi = st.angle + 0.02;
        for omega in [5.0, -5.0] {
            let f = s.stop_force(&st, phi, omega);
            assert!(f.normal > 0.0);
            assert!(f.vertical * st.vertical * omega < 0.0, "opposes the slide");
            let no_fric = st.side * f.normal * st.lever;
            assert!((f.torque - no_fric) * omega > 0.0, "dissipates");
            assert!((f.vertical.abs() - 0.4 * f.normal).abs() < 1e-3 * f.normal);
            let mut j = PoleImpulses::default();
            j.add(0, 1e-3, &f);
            let r = s.reaction(&j);
            let expect = (-st.side * f.normal * st.normal + f.vertical * Vector3::z()) * 1e-3;
            assert!((r.impulse() - expect).norm() < 1e-15);
            assert!((r.point - st.point).norm() < 1e-12);
            let m = r.moment_about(&w.hinge);
            let expect_m = (st.point - w.hinge).cross(&expect);
            assert!((m - expect_m).norm() < 1e-15);
        }
    }

    // The default cage seen by a wing of a robot hovering at its centre: a motor shaft
    // 10 mm off the centre (coupling.half_spacing_mm), the wing's φ = 0 toward a vertex
    // pole (yaw 0). Plain trig on the vertex positions R(cos θ_k, sin θ_k) − (10, 0) mm,
    // R = 95/√3 mm: the pole ahead is crossed at φ = 0 at 44.85 mm (mid-span), its two
    // neighbours at ±atan2(R sin 60°, R cos 60° − 10) = ±69.9° (the end of the ±70° stroke)
    // at 50.6 mm; turned by 30° (cage.yaw_deg = 30) the two nearest poles are crossed at
    // ±36.2° and 46.5 mm. Every stroke of a centred robot strikes a pole at mid-span.
    #[test]
    fn a_wing_at_the_cage_centre_meets_poles_at_mid_span() {
        let w = WingFrame {
            hinge: Point3::new(0.010, 0.0, 0.1),
            ..flat_frame(Point3::origin())
        };
        let r = 0.095 / 3f64.sqrt();
        for yaw in [0.0f64, 30.0] {
            let c = Cage::hexagon(
                0.095,
                yaw.to_radians(),
                0.0015,
                0.3,
                0.00045,
                law(0.3),
                WingYield::Rigid,
            );
            let s = c.wing_stops(&w, 0.0, &PoleStops::empty(c.law, c.wing));
            for (k, p) in c.poles.iter().enumerate() {
                let (x, y) = (p[0] - 0.010, p[1]);
                let d = x.hypot(y);
                let st = s.stops().iter().find(|st| st.pole == k);
                if d < w.r_tip && y.atan2(x).abs() < 1.3 {
                    let st = st.expect("in reach");
                    assert!((st.centre - y.atan2(x)).abs() < 1e-12, "{st:?}");
                    assert!((st.radius - d).abs() < 1e-12);
                }
            }
            let ahead = s
                .stops()
                .iter()
                .map(|st| st.centre.abs())
                .fold(f64::INFINITY, f64::min);
            let expect = if yaw == 0.0 {
                0.0
            } else {
                (r * 0.5).atan2(r * 30f64.to_radians().cos() - 0.010)
            };
            assert!((ahead - expect).abs() < 1e-12, "{yaw}: {ahead}");
        }
        // The neighbours at yaw 0: ±69.9°, 50.6 mm.
        let (x, y) = (r * 0.5 - 0.010, r * 60f64.to_radians().sin());
        assert!((y.atan2(x).to_degrees() - 69.9).abs() < 0.05);
        assert!((x.hypot(y) - 0.0506).abs() < 5e-5);
    }

    // More poles in reach than the fixed capacity: a ring of 8 poles at 50 mm around the
    // hinge, the wing at φ = 0.1: the 4 kept are the nearest in angle (0°, ±45°, and one of
    // ±90° — ties broken by order — all within 90° + 0.1 rad of φ), each once.
    #[test]
    fn capacity_keeps_the_nearest_poles() {
        let mut c = one_pole(0.0, 0.0, WingYield::Rigid, 0.0);
        c.poles = (0..8)
            .map(|k| {
                let a = f64::from(k) * PI / 4.0;
                [0.05 * a.cos(), 0.05 * a.sin()]
            })
            .collect();
        let w = flat_frame(Point3::new(0.0, 0.0, 0.1));
        let s = c.wing_stops(&w, 0.1, &PoleStops::empty(c.law, c.wing));
        assert_eq!(s.stops().len(), MAX_STOPS);
        let mut got: Vec<usize> = s.stops().iter().map(|st| st.pole).collect();
        got.sort_unstable();
        got.dedup();
        assert_eq!(got.len(), MAX_STOPS);
        for st in s.stops() {
            assert!((st.centre - 0.1).abs() <= FRAC_PI_2 + 0.1 + 1e-12, "{st:?}");
        }
        for want in [0, 1, 7] {
            assert!(got.contains(&want), "{got:?}");
        }
    }

    // A wing on a body yawed by 90° about z: its φ = 0 direction turns from +x to +y, so a
    // pole on the world +y axis is crossed at φ = 0 (independent: the rotation of x̂ by
    // 90° about ẑ is ŷ); the hinge moves with the body.
    #[test]
    fn frame_from_a_yawed_body() {
        let pose = Isometry3::new(Vector3::new(0.01, 0.0, 0.1), Vector3::z() * FRAC_PI_2);
        let w = WingFrame::from_body(
            &pose,
            &Point3::new(0.0, 0.0, 0.015),
            &Vector3::z_axis(),
            &Vector3::x_axis(),
            0.0075,
            0.0775,
        );
        assert!((w.hinge - Point3::new(0.01, 0.0, 0.115)).norm() < 1e-15);
        assert!((w.zero.into_inner() - Vector3::y()).norm() < 1e-15);
        let c = one_pole(0.01, 0.05, WingYield::Rigid, 0.0);
        let st = c
            .wing_stops(&w, -0.5, &PoleStops::empty(c.law, c.wing))
            .stops()[0];
        assert!(st.centre.abs() < 1e-12 && (st.radius - 0.05).abs() < 1e-12);
    }

    // A body tilted about y leans its top toward a pole at +x: the pole touches the upper
    // half and pushes −x there, above the CoM, so the torque about the CoM is about −y
    // (r × F with r = (·, 0, +), F = (−, 0, 0) gives a −y component).
    #[test]
    fn pole_on_the_upper_half_tips_the_body_back() {
        let c = one_pole(0.045, 0.0, WingYield::Rigid, 0.0);
        let body = BodyShape {
            radius: 0.02,
            below: 0.1,
            above: 0.1,
        };
        let pose = Isometry3::new(Vector3::new(0.0, 0.0, 0.15), Vector3::y() * 0.3);
        let (f, tq) = c.body_contact(&pose, &Vector3::zeros(), &Vector3::zeros(), &body);
        assert!(f.x < 0.0 && f.y.abs() < 1e-12 && f.z.abs() < 1e-12, "{f:?}");
        assert!(tq.y < 0.0 && tq.x.abs() < 1e-12, "{tq:?}");
    }

    // Body contact: a body pressed against a pole is pushed out along the horizontal from
    // the pole's axis with k·δ (no motion: no damping or friction), and resting on the
    // floor it is pushed up; sliding along the floor, friction opposes the slide with μN.
    #[test]
    fn body_contact_pushes_out() {
        let c = one_pole(0.0, 0.0, WingYield::Rigid, 0.3);
        let body = BodyShape {
            radius: 0.02,
            below: 0.1,
            above: 0.1,
        };
        let pose = Isometry3::translation(0.02, 0.0, 0.15);
        let (f, tq) = c.body_contact(&pose, &Vector3::zeros(), &Vector3::zeros(), &body);
        let pen = 0.0015 + 0.02 - 0.02;
        assert!((f - Vector3::new(4e4 * pen, 0.0, 0.0)).norm() < 1e-9);
        assert!(tq.norm() < 1e-12, "through the CoM's level: no torque");
        // On the floor, sliding along +x at 0.1 m/s.
        let pose = Isometry3::translation(0.5, 0.0, 0.119);
        let (f, tq) = c.body_contact(
            &pose,
            &Vector3::new(0.1, 0.0, 0.0),
            &Vector3::zeros(),
            &body,
        );
        let n = 4e4 * 0.001;
        assert!((f.z - n).abs() < 1e-9);
        assert!((f.x + 0.3 * n * (0.1f64 / 0.01).tanh()).abs() < 1e-9);
        // Friction at the bottom, below the CoM: it pitches the body (torque about y).
        assert!(tq.y.abs() > 0.0);
    }
}
