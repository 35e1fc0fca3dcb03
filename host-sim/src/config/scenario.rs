//! A scenario: the robot, the controller configuration, the fidelity and the run length,
//! as typed values of every key over the built-in defaults.
//!
//! ```
//! use dsa_sim::Scenario;
//! let mut s = Scenario::from_toml_str("[dsa]\nmu = 100\n[sim]\nfidelity = \"switching\"").unwrap();
//! s.edit(|p| p.wing.span_mm = 65.0).unwrap();
//! assert_eq!(s.params().dsa.mu, 100.0);
//! assert_eq!(s.wing().length, 65.0 * 1e-3);              // SI: m
//! // The lumped wing's inertia belongs to `wing.model = "lumped"` (refused on the default
//! // blade-element wing, where it would be ignored):
//! assert!(s.edit(|p| p.wing.inertia_g_mm2 = 650.0).is_err());
//! assert!(s.edit(|p| p.dsa.mu = -3.0).is_err());          // out of range: names key, value and range
//! assert!(s.set_from_text("dsa.muu", "3").is_err());      // a user's unknown key
//! ```
//!
//! Values are held in the units of the key names ([`Scenario::params`]); the SI view
//! ([`Scenario::dsa`], [`Scenario::estimator`], ...) is recomputed from them whenever they
//! change. [`Scenario::plant_model`], [`Scenario::adc_params`] and
//! [`Scenario::controller_config`] build the plant's and the controller's configuration.
//!
//! Code changes a scenario through [`Scenario::edit`] on the typed [`Params`]; by-name
//! access exists only for what a user typed: a TOML file ([`Scenario::from_toml_str`]),
//! `--set key=value` ([`Scenario::set_from_text`]) and Python dicts
//! ([`Scenario::set_from_value`], [`Scenario::user_value`]).

use std::collections::BTreeMap;
use std::path::Path;

use dsa_core::controller::{ControllerConfig, Mode};
use dsa_core::dsa::{Discretization, DsaParams};
use dsa_core::estimator::{
    Calibration, EstimatorConfig, FreeRunningConfig, LookupTable, SyncConfig,
};
use dsa_core::mapper::{MapperConfig, MappingMode, RlCompensation};
use dsa_core::sync_drive::SyncDriveConfig;

use crate::config::core_error::from_core_in;
#[cfg(test)]
use crate::config::keys::DefaultValue;
pub use crate::config::keys::Value;
use crate::config::keys::{KeySpec, Kind};
pub use crate::config::params::Fidelity;
use crate::config::params::{
    spec, AdcSi, AveragedModel, BodySi, BridgeSi, CageLayout, CageSi, CageWing, CalibrationForm,
    CalibrationSi, ControlSi, CouplingSi, DamperSi, DsaDiscretization, DsaSi, EstimatorMethod,
    EstimatorSi, FlightSi, MapperMode, MapperSi, MotorSi, ObstacleMode, ObstacleSi, Params,
    PitchModel, RlCompensationMode, SensorSi, Si, SimSi, Strings, SyncSi, TrackwaySi, TrialsSi,
    WingModel, WingPlanform, WingSi, KEY, KEYS,
};
use crate::config::units::{MICRO, MILLI, NANO};
use crate::error::SimError;
use crate::plant::adc::AdcParams;
use crate::plant::blade_element::{BladeElementWing, Planform};
use crate::plant::cage::{BodyShape, Cage, ContactLaw, WingYield};
use crate::plant::contact::Obstacle;
use crate::plant::coupling::CrossedStrings;
use crate::plant::force_sensor::KaiserLowpass;
use crate::plant::hold::Hold;
use crate::plant::motor::{BridgeParams, MotorParams};
use crate::plant::trackway::Trackway;
use crate::plant::wing::{Aero, MechState, Mechanics, WingExt};
use crate::plant::{AveragedPlant, PlantModel, SwitchingPlant};

/// A validated set of values for every key: the typed values in key units
/// ([`Scenario::params`]) and their SI view (one accessor per section).
#[derive(Clone, Debug, PartialEq)]
pub struct Scenario {
    params: Params,
    si: Si,
}

impl Default for Scenario {
    fn default() -> Self {
        Scenario::defaults()
    }
}

fn closest_key(key: &str) -> Option<String> {
    // Levenshtein distance, small strings only.
    fn lev(a: &str, b: &str) -> usize {
        let b: Vec<char> = b.chars().collect();
        let mut prev: Vec<usize> = (0..=b.len()).collect();
        for (i, ca) in a.chars().enumerate() {
            let mut cur = vec![i + 1; b.len() + 1];
            for (j, cb) in b.iter().enumerate() {
                cur[j + 1] = (prev[j] + usize::from(ca != *cb))
                    .min(prev[j + 1] + 1)
                    .min(cur[j] + 1);
            }
            prev = cur;
        }
        prev[b.len()]
    }
    KEYS.iter()
        .map(|s| (lev(key, s.key), s.key))
        .min()
        .filter(|(d, k)| *d <= 3.max(k.len() / 4))
        .map(|(_, k)| k.to_string())
}

fn unknown(key: &str) -> SimError {
    SimError::UnknownKey {
        key: key.to_string(),
        hint: closest_key(key),
    }
}

fn check_value(s: &KeySpec, v: Value) -> Result<Value, SimError> {
    let bad = |v: &Value| SimError::invalid(s.key, v, format!("must be {}", s.kind.describe()));
    match (s.kind, &v) {
        (Kind::Real { min, max, min_open }, Value::Num(x)) => {
            let ok = x.is_finite() && *x <= max && if min_open { *x > min } else { *x >= min };
            if ok {
                Ok(v)
            } else {
                Err(bad(&v))
            }
        }
        (Kind::Integer { min, max }, Value::Num(x)) => {
            if x.is_finite() && x.fract() == 0.0 && *x >= min as f64 && *x <= max as f64 {
                Ok(v)
            } else {
                Err(bad(&v))
            }
        }
        (Kind::Choice(c), Value::Text(t)) => {
            if c.contains(&t.as_str()) {
                Ok(v)
            } else {
                Err(bad(&v))
            }
        }
        (Kind::Text, Value::Text(_)) => Ok(v),
        (Kind::List { min, max }, Value::List(xs)) => {
            if xs.iter().all(|x| x.is_finite() && *x >= min && *x <= max) {
                Ok(v)
            } else {
                Err(bad(&v))
            }
        }
        _ => Err(bad(&v)),
    }
}

fn from_toml(v: &toml::Value) -> Option<Value> {
    match v {
        toml::Value::Float(x) => Some(Value::Num(*x)),
        toml::Value::Integer(i) => Some(Value::Num(*i as f64)),
        toml::Value::String(s) => Some(Value::Text(s.clone())),
        toml::Value::Array(a) => a
            .iter()
            .map(|x| match x {
                toml::Value::Float(f) => Some(*f),
                toml::Value::Integer(i) => Some(*i as f64),
                _ => None,
            })
            .collect::<Option<Vec<f64>>>()
            .map(Value::List),
        _ => None,
    }
}

impl Scenario {
    /// The built-in default robot at the paper's operating point, with the calibrated
    /// blade-element wing (`wing.model = "blade_element"`, docs/physics.md §14); the
    /// lumped wing of the Fig. 3–5 results is `p.wing.model = WingModel::Lumped` (or
    /// `scenarios/nominal.toml`).
    #[must_use]
    pub fn defaults() -> Scenario {
        Scenario::of(Params::default())
    }

    fn of(params: Params) -> Scenario {
        let si = Si::of(&params);
        Scenario { params, si }
    }

    /// Parses a TOML document of `[section]` tables over the defaults.
    pub fn from_toml_str(text: &str) -> Result<Scenario, SimError> {
        let table: toml::Table = text
            .parse()
            .map_err(|e: toml::de::Error| SimError::Toml(e.to_string().trim_end().to_string()))?;
        let mut s = Scenario::defaults();
        for (section, body) in &table {
            let toml::Value::Table(body) = body else {
                // A key outside any [section]: suggest the sectioned key it probably meant.
                let suffix = format!(".{section}");
                let hint = KEYS
                    .iter()
                    .find(|s| s.key.ends_with(&suffix))
                    .map(|s| s.key.to_string())
                    .or_else(|| closest_key(section));
                return Err(SimError::UnknownKey {
                    key: section.clone(),
                    hint,
                });
            };
            for (name, v) in body {
                let key = format!("{section}.{name}");
                let spec = spec(&key).ok_or_else(|| unknown(&key))?;
                let value = from_toml(v).ok_or_else(|| {
                    SimError::invalid(&key, v, format!("must be {}", spec.kind.describe()))
                })?;
                s.set_checked(spec, value)?;
            }
        }
        s.check_consistency()?;
        Ok(s)
    }

    /// Reads a TOML scenario file of at most
    /// [`MAX_SCENARIO_BYTES`](crate::io::limits::MAX_SCENARIO_BYTES) (1 MiB; a larger file, or
    /// an endless stream such as `/dev/zero`, is refused after reading at most that much).
    pub fn from_toml_file(path: &Path) -> Result<Scenario, SimError> {
        let bytes = crate::io::limits::read_limited(
            path,
            crate::io::limits::MAX_SCENARIO_BYTES,
            "scenario file",
        )?;
        let text = String::from_utf8(bytes).map_err(|_| SimError::Io {
            path: path.display().to_string(),
            source: std::io::Error::new(
                std::io::ErrorKind::InvalidData,
                "stream did not contain valid UTF-8",
            ),
        })?;
        Scenario::from_toml_str(&text)
    }

    /// Sets the key a user named from text as written on a command line (`--set
    /// key=text`): a number, a word, or a TOML array (`[0.1, 0.2]`). Checks the key's range,
    /// not the cross-key rules ([`Scenario::check_consistency`]). Code changes values with
    /// [`Scenario::edit`].
    pub fn set_from_text(&mut self, user_key: &str, text: &str) -> Result<(), SimError> {
        let spec = spec(user_key).ok_or_else(|| unknown(user_key))?;
        let t = text.trim();
        let value = match spec.kind {
            Kind::Choice(_) | Kind::Text => Value::Text(t.trim_matches('"').to_string()),
            Kind::List { .. } => {
                let doc = format!("x = {t}");
                let parsed: Option<Value> = doc
                    .parse::<toml::Table>()
                    .ok()
                    .and_then(|tb| tb.get("x").and_then(from_toml));
                match parsed {
                    Some(v @ Value::List(_)) => v,
                    _ => {
                        return Err(SimError::invalid(
                            user_key,
                            t,
                            format!("must be {}", spec.kind.describe()),
                        ))
                    }
                }
            }
            Kind::Real { .. } | Kind::Integer { .. } => match t.parse::<f64>() {
                Ok(x) => Value::Num(x),
                Err(_) => {
                    return Err(SimError::invalid(
                        user_key,
                        t,
                        format!("must be {}", spec.kind.describe()),
                    ))
                }
            },
        };
        self.set_checked(spec, value)
    }

    /// Sets the key a user named to a value given typed (a Python number or list),
    /// checking its range (not the cross-key rules).
    pub fn set_from_value(&mut self, user_key: &str, v: Value) -> Result<(), SimError> {
        let spec = spec(user_key).ok_or_else(|| unknown(user_key))?;
        self.set_checked(spec, v)
    }

    fn set_checked(&mut self, spec: &KeySpec, v: Value) -> Result<(), SimError> {
        let v = check_value(spec, v)?;
        if !self.params.assign(spec.key, &v) {
            return Err(SimError::invalid(
                spec.key,
                &v,
                format!("must be {}", spec.kind.describe()),
            ));
        }
        self.si = Si::of(&self.params);
        Ok(())
    }

    /// The value of the key a user named (Python's `Scenario.get`), `None` if there is no
    /// such key.
    #[must_use]
    pub fn user_value(&self, user_key: &str) -> Option<Value> {
        self.entries()
            .into_iter()
            .find(|(s, _)| s.key == user_key)
            .map(|(_, v)| v)
    }

    /// Changes values through the typed [`Params`] (key units), then checks every changed
    /// key's range (in declaration order) and the cross-key rules, and recomputes the SI
    /// view. On an error the scenario is left as it was.
    ///
    /// ```
    /// use dsa_sim::Scenario;
    /// let mut s = Scenario::defaults();
    /// s.edit(|p| {
    ///     p.dsa.mu = 100.0;
    ///     p.dsa.r3_per_s = 30.0;
    /// })
    /// .unwrap();
    /// assert_eq!(s.dsa().r3, 30.0);
    /// let e = s.edit(|p| p.sim.analysis_window_s = 5.0).unwrap_err();
    /// assert!(e.to_string().contains("sim.duration_s"), "{e}");
    /// assert_eq!(s.params().sim.analysis_window_s, 1.0);
    /// ```
    pub fn edit(&mut self, f: impl FnOnce(&mut Params)) -> Result<(), SimError> {
        let mut p = self.params.clone();
        f(&mut p);
        for ((spec, old), new) in KEYS.iter().zip(self.params.values()).zip(p.values()) {
            if old != new {
                check_value(spec, new)?;
            }
        }
        let next = Scenario::of(p);
        next.check_consistency()?;
        *self = next;
        Ok(())
    }

    /// Every value in key units, typed, by section.
    #[must_use]
    pub fn params(&self) -> &Params {
        &self.params
    }

    /// Every value in SI, by section.
    #[must_use]
    pub fn si(&self) -> &Si {
        &self.si
    }

    /// Every key with its value, in declaration order (for printing).
    #[must_use]
    pub fn entries(&self) -> Vec<(&'static KeySpec, Value)> {
        KEYS.iter().zip(self.params.values()).collect()
    }

    /// All values, keyed and sorted by key, for logs and `--json`.
    #[must_use]
    pub fn values(&self) -> BTreeMap<&'static str, Value> {
        self.entries()
            .into_iter()
            .map(|(s, v)| (s.key, v))
            .collect()
    }

    /// The scenario as TOML (every key, sections in order).
    #[must_use]
    pub fn to_toml(&self) -> String {
        let mut out = String::new();
        let mut section = "";
        for (s, value) in self.entries() {
            let (sec, name) = (s.section(), s.name());
            if sec != section {
                if !out.is_empty() {
                    out.push('\n');
                }
                out.push_str(&format!("[{sec}]\n"));
                section = sec;
            }
            let v = match &value {
                Value::Num(x) => format!("{x:?}"),
                // TOML's own quoting: Rust's `{:?}` writes escapes TOML lacks (`\0`).
                Value::Text(t) => toml::Value::String(t.clone()).to_string(),
                Value::List(v) => format!(
                    "[{}]",
                    v.iter()
                        .map(|x| format!("{x:?}"))
                        .collect::<Vec<_>>()
                        .join(", ")
                ),
            };
            out.push_str(&format!("{name} = {v}\n"));
        }
        out
    }

    /// Cross-key rules that single-key ranges cannot express.
    pub fn check_consistency(&self) -> Result<(), SimError> {
        let p = &self.params;
        let dur = p.sim.duration_s;
        let win = p.sim.analysis_window_s;
        if win > dur {
            return Err(SimError::invalid(
                KEY.sim.analysis_window_s,
                win,
                format!("must be ≤ sim.duration_s = {dur}"),
            ));
        }
        if p.control.supply_max_v < p.control.supply_min_v {
            return Err(SimError::invalid(
                KEY.control.supply_max_v,
                p.control.supply_max_v,
                format!(
                    "must be ≥ control.supply_min_v = {}",
                    p.control.supply_min_v
                ),
            ));
        }
        if p.calibration.form == CalibrationForm::Table {
            self.core_calibration()?;
        }
        let (on, off) = (p.obstacle.t_on_s, p.obstacle.t_off_s);
        if off <= on {
            return Err(SimError::invalid(
                KEY.obstacle.t_off_s,
                off,
                format!("must be > obstacle.t_on_s = {on}"),
            ));
        }
        let (on, off) = (p.catch.t_on_s, p.catch.t_off_s);
        if off < on {
            return Err(SimError::invalid(
                KEY.catch.t_off_s,
                off,
                format!("must be ≥ catch.t_on_s = {on}"),
            ));
        }
        if p.sensor.passband_hz >= 0.5 * p.control.pwm_hz {
            return Err(SimError::invalid(
                KEY.sensor.passband_hz,
                p.sensor.passband_hz,
                format!(
                    "must be below the sensor's Nyquist frequency control.pwm_hz/2 = {}",
                    0.5 * p.control.pwm_hz
                ),
            ));
        }
        crate::config::rules::check(self)?;
        self.controller_config()?;
        Ok(())
    }

    /// Plant fidelity.
    #[must_use]
    pub fn fidelity(&self) -> Fidelity {
        self.si.sim.fidelity
    }

    /// Controller mode.
    #[must_use]
    pub fn mode(&self) -> Mode {
        self.si.sim.mode
    }

    /// Output-shaft mechanics in SI. The cut wing's inertia and drag are combined in key
    /// units and scaled once, as they always were.
    #[must_use]
    pub fn mechanics(&self) -> Mechanics {
        let (p, si) = (&self.params, &self.si);
        if p.wing.model == WingModel::BladeElement {
            return self.blade_element_mechanics();
        }
        let keep = 1.0 - p.wing.cut_fraction;
        Mechanics {
            inertia: (p.wing.inertia_g_mm2 * keep.powi(3) + p.motor.inertia_g_mm2) * NANO.to_si,
            stiffness: si.wing.stiffness,
            drag: p.wing.drag_n_mm_s2_per_rad2 * keep.powi(4) * MILLI.to_si,
            viscous: si.motor.viscous,
            coulomb: si.motor.coulomb,
            stop_angle: si.wing.stop_angle,
            stop_stiffness: si.wing.stop_stiffness,
            stop_damping: si.wing.stop_damping,
            load: crate::plant::wing::Load::Free,
            aero: Aero::Lumped,
            hold: None,
        }
    }

    /// The blade-element wing of `wing.*` (cut by `wing.cut_fraction`), whatever
    /// `wing.model` says.
    #[must_use]
    pub fn blade_element_wing(&self) -> BladeElementWing {
        let w = &self.si.wing;
        BladeElementWing {
            planform: match w.planform {
                WingPlanform::Elliptic => Planform::Elliptic,
                WingPlanform::Rectangular => Planform::Rectangular,
            },
            root_offset: w.root_offset,
            length: w.length,
            chord: w.chord,
            cut_fraction: w.cut_fraction,
            membrane_density: w.membrane_density,
            spar_density: w.spar_density,
            hub_inertia: w.hub_inertia,
            air_density: w.air_density,
            hinge_stiffness: w.hinge_stiffness,
            pitch_stop: w.pitch_stop,
            elements: w.elements as usize,
        }
    }

    /// `wing.model = blade_element`: inertia from the geometry, the quasi-steady drag and
    /// lift, the hinge losses on top of the gearbox's; `wing.inertia_g_mm2` and
    /// `wing.drag_n_mm_s2_per_rad2` are not used.
    fn blade_element_mechanics(&self) -> Mechanics {
        let si = &self.si;
        let wing = self.blade_element_wing();
        Mechanics {
            inertia: wing.inertia().total() + si.motor.inertia,
            stiffness: si.wing.stiffness,
            drag: 0.0,
            viscous: si.motor.viscous + si.wing.hinge_viscous,
            coulomb: si.motor.coulomb + si.wing.hinge_coulomb,
            stop_angle: si.wing.stop_angle,
            stop_stiffness: si.wing.stop_stiffness,
            stop_damping: si.wing.stop_damping,
            load: crate::plant::wing::Load::Free,
            aero: self.blade_element_aero(&wing),
            hold: None,
        }
    }

    /// The blade-element aerodynamics: [`Aero::BladeElement`] at the defaults
    /// (`wing.pitch_model = quasi_static`, `motor.gear_mesh_loss = 0`, bit-identical to the
    /// model before those keys), [`Aero::BladeElementExt`] otherwise.
    fn blade_element_aero(&self, wing: &BladeElementWing) -> Aero {
        let (p, si) = (&self.params, &self.si);
        let pitch = (p.wing.pitch_model == PitchModel::Dynamic).then(|| {
            wing.pitch_dynamics(
                si.wing.pitch_damping,
                si.wing.pitch_stop_stiffness,
                si.wing.pitch_stop_damping,
            )
        });
        if pitch.is_none() && p.motor.gear_mesh_loss == 0.0 {
            Aero::BladeElement(wing.aero())
        } else {
            Aero::BladeElementExt(WingExt {
                qs: wing.aero(),
                pitch,
                gear_mesh: si.motor.gear_mesh_loss,
            })
        }
    }

    /// The mapper's RL compensation of `mapper.rl_compensation` (`None` when off), from
    /// what the board is configured with — the motor's R and L (`motor.resistance_ohm`,
    /// `motor.inductance_uh`, as the torque law takes R and K_t), the controller's K_e
    /// (`calibration.ke_v_s_per_rad`, not the plant's `motor.ke_v_s_per_rad`) and the
    /// bridge's diode drop (`bridge.diode_drop_v`); the period is set from `control.pwm_hz`
    /// when the controller configuration is built.
    #[must_use]
    pub fn rl_compensation(&self) -> Option<RlCompensation> {
        let p = &self.params;
        (p.mapper.rl_compensation == RlCompensationMode::On).then(|| RlCompensation {
            resistance_ohm: p.motor.resistance_ohm as f32,
            inductance_h: self.si.motor.inductance as f32,
            ke_v_s_per_rad: p.calibration.ke_v_s_per_rad as f32,
            diode_drop_v: p.bridge.diode_drop_v as f32,
            period_s: (1.0 / p.control.pwm_hz) as f32,
        })
    }

    /// The hand catch with its on and off times (s), if the scenario has one due before
    /// the end of the run (`catch.t_on_s` < `sim.duration_s`).
    #[must_use]
    pub fn catch_event(&self) -> Option<(Hold, f64, f64)> {
        let c = &self.si.catch;
        let hold = Hold {
            angle: 0.0,
            stiffness: c.stiffness,
            damping: c.damping,
        };
        (c.t_on < self.si.sim.duration && c.t_off > c.t_on).then_some((hold, c.t_on, c.t_off))
    }

    /// The obstacle with its on and off times (s), if the scenario has one.
    #[must_use]
    pub fn obstacle_event(&self) -> Option<(Obstacle, f64, f64)> {
        let o = &self.si.obstacle;
        if o.mode != ObstacleMode::Rigid {
            return None;
        }
        Some((
            Obstacle {
                angle: o.angle,
                stiffness: o.stiffness,
                damping: o.damping,
            },
            o.t_on,
            o.t_off,
        ))
    }

    /// The free-flight cage of `cage.*` (`None`: `cage.layout = "none"`, open air).
    #[must_use]
    pub fn cage(&self) -> Option<Cage> {
        let c = &self.si.cage;
        if c.layout != CageLayout::Hexagon {
            return None;
        }
        Some(Cage::hexagon(
            c.spacing,
            c.yaw,
            0.5 * c.pole_diameter,
            c.height,
            0.5 * c.spar_diameter,
            self.contact_law(),
            self.wing_yield(),
        ))
    }

    /// Section `cage` in SI (`Scenario::cage` builds the cage itself).
    #[must_use]
    pub fn cage_si(&self) -> &CageSi {
        &self.si.cage
    }

    /// The wing–pole and body contact law of `cage.*`.
    #[must_use]
    pub fn contact_law(&self) -> ContactLaw {
        let c = &self.si.cage;
        ContactLaw {
            stiffness: c.contact_stiffness,
            damping: c.contact_damping,
            friction: c.friction,
            slide_speed: c.slide_speed,
        }
    }

    /// How the wing yields to a pole (`cage.wing`): the spar's `EI = E π d⁴/64` when
    /// compliant.
    #[must_use]
    pub fn wing_yield(&self) -> WingYield {
        let c = &self.si.cage;
        match c.wing {
            CageWing::Rigid => WingYield::Rigid,
            CageWing::Compliant => WingYield::Compliant {
                rigidity: c.spar_modulus * std::f64::consts::PI * c.spar_diameter.powi(4) / 64.0,
            },
        }
    }

    /// The body's contact capsule (`cage.body_*`).
    #[must_use]
    pub fn body_shape(&self) -> BodyShape {
        let c = &self.si.cage;
        BodyShape {
            radius: c.body_radius,
            below: c.body_below,
            above: c.body_above,
        }
    }

    /// The force sensor's FIR at the PWM (sample) rate.
    #[must_use]
    pub fn force_filter(&self) -> KaiserLowpass {
        let s = &self.si.sensor;
        KaiserLowpass::design(
            self.si.control.pwm_frequency,
            s.passband,
            s.stopband_db,
            s.steepness,
        )
    }

    /// The robot body on the trackway's rails.
    #[must_use]
    pub fn trackway_body(&self) -> Trackway {
        let t = &self.si.trackway;
        Trackway {
            mass: t.mass,
            top: t.top,
            friction: t.friction,
            damping: t.damping,
            tether_density: t.tether_density,
            tether_stiffness: t.tether_stiffness,
        }
    }

    /// The crossed coupling strings of a two-wing run (`None`: uncoupled).
    #[must_use]
    pub fn strings(&self) -> Option<CrossedStrings> {
        let c = &self.si.coupling;
        (c.strings == Strings::Crossed).then_some(CrossedStrings {
            arm: c.arm,
            half_spacing: c.half_spacing,
            stiffness: c.stiffness,
            damping: c.damping,
        })
    }

    /// The mode switch event `(time s, mode)`, if any.
    #[must_use]
    pub fn mode_switch(&self) -> Option<(f64, Mode)> {
        let s = &self.si.sim;
        s.switch_mode.mode().map(|m| (s.switch_time, m))
    }

    /// Motor constants in SI.
    #[must_use]
    pub fn motor_params(&self) -> MotorParams {
        let m = &self.si.motor;
        MotorParams {
            resistance: m.resistance,
            inductance: m.inductance,
            ke: m.ke,
            kt: m.kt,
            gear_ratio: m.gear_ratio,
        }
    }

    /// Bridge parameters.
    #[must_use]
    pub fn bridge_params(&self) -> BridgeParams {
        let b = &self.si.bridge;
        BridgeParams {
            supply_v: b.supply,
            diode_drop_v: b.diode_drop,
            float_diode_drop_v: b.float_diode_drop,
        }
    }

    /// ADC parameters in SI.
    #[must_use]
    pub fn adc_params(&self) -> AdcParams {
        let a = &self.si.adc;
        AdcParams {
            bits: a.bits,
            vref_v: a.vref,
            divider_ratio: a.divider_ratio,
            divider_reference_v: a.divider_reference,
            noise_rms_v: a.noise_rms,
            free_running_hz: a.free_running_rate,
            free_running_phase_s: a.free_running_phase,
        }
    }

    /// The plant's physical pieces.
    #[must_use]
    pub fn plant_model(&self) -> PlantModel {
        PlantModel {
            mech: self.mechanics(),
            motor: self.motor_params(),
            bridge: self.bridge_params(),
            divider_reference_v: self.si.adc.divider_reference,
        }
    }

    /// The averaged-fidelity plant of this scenario, at its initial state
    /// (`sim.averaged_step_us`, `sim.averaged_model`).
    #[must_use]
    pub fn averaged_plant(&self) -> AveragedPlant {
        AveragedPlant::new(
            self.plant_model(),
            self.initial_state(),
            self.si.sim.averaged_step,
            self.si.sim.averaged_model == AveragedModel::Ideal,
        )
    }

    /// The switching-fidelity plant of this scenario, at its initial state
    /// (`sim.switching_step_us`).
    #[must_use]
    pub fn switching_plant(&self) -> SwitchingPlant {
        SwitchingPlant::new(
            self.plant_model(),
            self.initial_state(),
            self.si.sim.switching_step,
        )
    }

    /// Initial mechanical state.
    #[must_use]
    pub fn initial_state(&self) -> MechState {
        MechState {
            phi: self.si.sim.initial_phi,
            omega: self.si.sim.initial_phi_dot,
        }
    }

    /// PWM period (s).
    #[must_use]
    pub fn period_s(&self) -> f64 {
        1.0 / self.si.control.pwm_frequency
    }

    fn core_calibration(&self) -> Result<Calibration, SimError> {
        let c = &self.params.calibration;
        if c.form == CalibrationForm::Table {
            let (v, w) = (&c.table_volts, &c.table_omega_rad_s);
            if v.len() != w.len() {
                return Err(SimError::invalid(
                    KEY.calibration.table_omega_rad_s,
                    format!("{} points", w.len()),
                    format!(
                        "must have as many points as calibration.table_volts ({})",
                        v.len()
                    ),
                ));
            }
            let pts: Vec<(f32, f32)> = v
                .iter()
                .zip(w)
                .map(|(a, b)| (*a as f32, *b as f32))
                .collect();
            Ok(Calibration::Table(
                LookupTable::try_new(&pts).map_err(|e| from_core_in(e, &self.params))?,
            ))
        } else {
            Ok(Calibration::Linear {
                ke_v_s_per_rad: c.ke_v_s_per_rad as f32,
                offset_v: c.offset_v as f32,
            })
        }
    }

    /// The dsa-core controller configuration this scenario describes. Built from the
    /// key-unit values in `f32`, scaled in `f32` (the core's arithmetic).
    pub fn controller_config(&self) -> Result<ControllerConfig, SimError> {
        let p = &self.params;
        // The f32 factors of the declared scales: exactly the f32 literals 1e-6 and 1e-3.
        let micro = MICRO.to_si as f32;
        let milli = MILLI.to_si as f32;
        let pwm_hz = p.control.pwm_hz as f32;
        let dsa = DsaParams::builder()
            .mu(p.dsa.mu as f32)
            .r3_per_s(p.dsa.r3_per_s as f32)
            .kappa(p.dsa.kappa as f32)
            .sample_period_s(1.0 / pwm_hz)
            .numerator(p.dsa.numerator)
            .discretization(match p.dsa.discretization {
                DsaDiscretization::Bilinear => Discretization::Bilinear { prewarp_hz: None },
                DsaDiscretization::Zoh => Discretization::ZeroOrderHold,
            })
            .try_build()
            .map_err(|e| from_core_in(e, p))?;
        let e = &p.estimator;
        let estimator = match e.method {
            EstimatorMethod::FreeRunning => EstimatorConfig::FreeRunning(FreeRunningConfig {
                sample_rate_hz: p.adc.free_running_hz as f32,
                on_threshold_v: e.on_threshold_v as f32,
                max_gap_s: e.max_gap_us as f32 * micro,
            }),
            EstimatorMethod::Synchronized => EstimatorConfig::Synchronized(SyncConfig {
                blanking_s: e.blanking_us as f32 * micro,
                samples: e.samples,
                spacing_s: e.spacing_us as f32 * micro,
                guard_s: e.guard_us as f32 * micro,
                reject_above_v: e.reject_above_v as f32,
            }),
        };
        let mode = match p.mapper.mode {
            MapperMode::Torque => MappingMode::Torque {
                torque_per_unit_n_m: p.mapper.torque_per_unit_n_mm as f32 * milli,
                resistance_ohm: p.motor.resistance_ohm as f32,
                kt_n_m_per_a: p.motor.kt_n_mm_per_a as f32 * milli,
                ke_v_s_per_rad: p.calibration.ke_v_s_per_rad as f32,
            },
            MapperMode::Voltage => MappingMode::Voltage {
                gain_per_unit: p.mapper.gain_per_unit as f32,
            },
        };
        ControllerConfig::builder()
            .pwm_hz(pwm_hz)
            .dsa(dsa)
            .estimator(estimator)
            .calibration(self.core_calibration()?)
            .mapper(MapperConfig {
                duty_max: p.mapper.duty_max as f32,
                deadband: p.mapper.deadband as f32,
                mode,
                rl_compensation: self.rl_compensation(),
            })
            .sync(SyncDriveConfig {
                amplitude: p.sync.amplitude as f32,
                frequency_hz: p.sync.frequency_hz as f32,
                phase_rad: p.sync.phase_deg as f32 * std::f32::consts::PI / 180.0,
                waveform: p.sync.waveform,
                band_start_hz: p.sync.band_start_hz as f32,
                band_end_hz: p.sync.band_end_hz as f32,
                chirp_duration_s: p.sync.chirp_duration_s as f32,
                tones: p.sync.multisine_tones,
            })
            .supply_range_v(p.control.supply_min_v as f32, p.control.supply_max_v as f32)
            .max_stale_periods(p.control.max_stale_periods)
            .try_build()
            .map_err(|e| from_core_in(e, p))
    }
}

/// The SI view, one accessor per section (`s.dsa().r3` in 1/s, `s.estimator().blanking`
/// in s, `s.wing().inertia` in kg·m²).
macro_rules! section_accessors {
    ($($sec:ident: $Si:ident),* $(,)?) => {
        impl Scenario {
            $(
                #[doc = concat!("Section `", stringify!($sec), "` in SI.")]
                #[must_use]
                pub fn $sec(&self) -> &$Si {
                    &self.si.$sec
                }
            )*
        }
    };
}

section_accessors!(
    sim: SimSi,
    wing: WingSi,
    motor: MotorSi,
    bridge: BridgeSi,
    adc: AdcSi,
    control: ControlSi,
    dsa: DsaSi,
    mapper: MapperSi,
    estimator: EstimatorSi,
    calibration: CalibrationSi,
    sync: SyncSi,
    obstacle: ObstacleSi,
    sensor: SensorSi,
    coupling: CouplingSi,
    trackway: TrackwaySi,
    body: BodySi,
    damper: DamperSi,
    flight: FlightSi,
    trials: TrialsSi,
);

#[cfg(test)]
mod tests {
    use super::*;

    // The defaults are valid and round-trip through TOML.
    #[test]
    fn defaults_round_trip() {
        let s = Scenario::defaults();
        s.check_consistency().unwrap();
        let t = s.to_toml();
        let back = Scenario::from_toml_str(&t).unwrap();
        assert_eq!(back, s);
    }

    // Errors name the key, the value and the range.
    #[test]
    fn errors_name_key_value_range() {
        let e = Scenario::from_toml_str("[wing]\ninertia_g_mm2 = -5").unwrap_err();
        let m = e.to_string();
        assert!(
            m.contains("wing.inertia_g_mm2") && m.contains("-5") && m.contains("(0, "),
            "{m}"
        );
        let e = Scenario::from_toml_str("[wing]\ninertia_gmm2 = 5").unwrap_err();
        assert!(e.to_string().contains("wing.inertia_g_mm2"), "{e}");
        let e = Scenario::from_toml_str("mu = 5").unwrap_err();
        assert!(e.to_string().contains("mu"), "{e}");
        let mut s = Scenario::defaults();
        let e = s.set_from_text("sim.fidelity", "exact").unwrap_err();
        assert!(e.to_string().contains("averaged, switching"), "{e}");
        let e = s.set_from_text("adc.bits", "12.5").unwrap_err();
        assert!(e.to_string().contains("integer"), "{e}");
        // A dsa-core cross-field rule, translated to our key names.
        let e = Scenario::from_toml_str("[mapper]\nduty_max = 0.99\nrl_compensation = \"off\"")
            .unwrap_err();
        assert!(e.to_string().contains("mapper.duty_max"), "{e}");
        // With the RL compensation on, its own rule: L/R within the coast time,
        // L/R ≤ (1 − duty_max)·T/2; 1000 µH / 9 Ω = 111 µs > 0.3 × 500 µs / 2 = 75 µs.
        let e = Scenario::from_toml_str("[motor]\ninductance_uh = 1000").unwrap_err();
        assert!(e.to_string().contains("motor.inductance_uh"), "{e}");
        let e = Scenario::from_toml_str("[sim]\nanalysis_window_s = 5").unwrap_err();
        assert!(e.to_string().contains("sim.duration_s"), "{e}");
    }

    // Table calibrations come through as lists.
    #[test]
    fn table_calibration() {
        let s = Scenario::from_toml_str(
            "[calibration]\nform = \"table\"\ntable_volts = [-1, 0, 1]\ntable_omega_rad_s = [-64, 0, 64]",
        )
        .unwrap();
        let c = s.controller_config().unwrap();
        assert!(matches!(c.calibration(), Calibration::Table(_)));
        let e = Scenario::from_toml_str(
            "[calibration]\nform = \"table\"\ntable_volts = [-1, 0, 1]\ntable_omega_rad_s = [64, 0, 64]",
        )
        .unwrap_err();
        assert!(
            e.to_string().contains("calibration.table_omega_rad_s"),
            "{e}"
        );
    }

    // An unknown key, in a file or as a user's `--set`, is refused with the nearest key.
    #[test]
    fn unknown_keys_name_the_nearest_key() {
        let e = Scenario::from_toml_str("[estimator]\nblanking_s = 20").unwrap_err();
        assert_eq!(
            e.to_string(),
            "unknown key `estimator.blanking_s` (did you mean `estimator.blanking_us`?)"
        );
        let e = Scenario::from_toml_str("r3_per_s = 20").unwrap_err();
        assert!(
            e.to_string().contains("did you mean `dsa.r3_per_s`?"),
            "{e}"
        );
        let mut s = Scenario::defaults();
        let e = s.set_from_text("sim.duraton_s", "1").unwrap_err();
        assert_eq!(
            e.to_string(),
            "unknown key `sim.duraton_s` (did you mean `sim.duration_s`?)"
        );
        let e = s
            .set_from_value("coupling.inertia_rato", Value::Num(1.0))
            .unwrap_err();
        assert!(
            matches!(e, SimError::UnknownKey { hint: Some(ref h), .. } if h == "coupling.inertia_ratio")
        );
        // Far from every key: no hint.
        let e = s.set_from_text("zzzz.qqqq_per_fortnight", "1").unwrap_err();
        assert!(matches!(e, SimError::UnknownKey { hint: None, .. }), "{e}");
        assert!(s.user_value("dsa.muu").is_none());
        assert_eq!(s.user_value("dsa.mu"), Some(Value::Num(125.0)));
    }

    // The declaration: defaults typed as declared, the SI view is value × scale, names of
    // KEY and KEYS agree, non-numeric keys have no scale, dsa-core's limits are dsa-core's.
    #[test]
    fn declaration_is_consistent() {
        use crate::config::params::Params;
        use crate::config::units::Scale;
        let s = Scenario::defaults();
        for (spec, v) in s.entries() {
            let d = match spec.default {
                DefaultValue::Num(x) => Value::Num(x),
                DefaultValue::Str(t) => Value::Text(t.to_string()),
                DefaultValue::EmptyList => Value::List(Vec::new()),
            };
            assert_eq!(v, d, "{}", spec.key);
            check_value(spec, v.clone()).unwrap();
            if !matches!(spec.kind, Kind::Real { .. }) {
                assert_eq!(spec.scale, Scale::ONE, "{}", spec.key);
            }
            assert!(
                spec.scale.to_si * spec.scale.from_si - 1.0 < 1e-15,
                "{}",
                spec.key
            );
        }
        let p = Params::default();
        assert_eq!(s.estimator().blanking, p.estimator.blanking_us * 1e-6);
        assert_eq!(s.wing().inertia, p.wing.inertia_g_mm2 * 1e-9);
        assert_eq!(
            s.sync().phase,
            p.sync.phase_deg * std::f64::consts::PI / 180.0
        );
        assert_eq!(s.coupling().stiffness, p.coupling.stiffness_n_per_mm * 1e3);
        assert_eq!(s.dsa().r3, 60.0);
        assert_eq!(KEY.estimator.blanking_us, "estimator.blanking_us");
        assert_eq!(
            KEYS.iter().filter(|k| k.key.starts_with("sim.")).count(),
            13
        );
        let lim = |key: &str| match spec(key).unwrap().kind {
            Kind::Real { max, .. } => max,
            Kind::Integer { max, .. } => max as f64,
            _ => f64::NAN,
        };
        assert_eq!(lim("dsa.mu"), f64::from(dsa_core::dsa::MU_MAX));
        assert_eq!(lim("dsa.r3_per_s"), f64::from(dsa_core::dsa::R3_MAX_PER_S));
        assert_eq!(lim("dsa.kappa"), f64::from(dsa_core::dsa::KAPPA_MAX));
        assert_eq!(
            lim("estimator.samples"),
            dsa_core::estimator::SYNC_MAX_SAMPLES as f64
        );
        let table = spec("calibration.table_volts").unwrap().doc;
        let n = dsa_core::estimator::TABLE_MAX_POINTS;
        assert!(table.contains(&format!("2–{n} points")), "{table}");
        // The f32 factors of controller_config are the f32 literals they replaced.
        assert_eq!(MICRO.to_si as f32, 1e-6_f32);
        assert_eq!(MILLI.to_si as f32, 1e-3_f32);
    }

    // An edit checks the keys it changed and the cross-key rules, and leaves the
    // scenario unchanged when it fails; integers and words are typed.
    #[test]
    fn edit_validates_and_is_atomic() {
        let mut s = Scenario::defaults();
        let e = s
            .edit(|p| {
                p.dsa.mu = 200.0;
                p.adc.bits = 30;
            })
            .unwrap_err();
        assert_eq!(
            e.to_string(),
            "adc.bits = 30: must be an integer in [6, 24]"
        );
        assert_eq!(s, Scenario::defaults());
        let e = s.edit(|p| p.sim.duration_s = f64::NAN).unwrap_err();
        assert!(e.to_string().starts_with("sim.duration_s = NaN"), "{e}");
        let e = s.edit(|p| p.estimator.blanking_us = 900.0).unwrap_err();
        assert!(e.to_string().starts_with("estimator.blanking_us = "), "{e}");
        s.edit(|p| {
            p.sim.seed = 7;
            p.sim.fidelity = Fidelity::Switching;
            p.estimator.method = EstimatorMethod::FreeRunning;
        })
        .unwrap();
        assert_eq!(s.values()["sim.seed"], Value::Num(7.0));
        assert!(s.to_toml().contains("seed = 7.0\n"));
        assert!(s.to_toml().contains("method = \"free_running\"\n"));
        assert_eq!(s.fidelity(), Fidelity::Switching);
        assert_eq!(Scenario::from_toml_str(&s.to_toml()).unwrap(), s);
    }
}
