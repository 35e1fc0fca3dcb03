//! The scenario keys, each declared once: name (with its unit), type, allowed range,
//! default, SI scale and SI field, doc.
//!
//! Every key is `section.name_unit`, the same in TOML, on the command line (`--set`) and in
//! Python. [`Params`] holds the values in the units the names say (the paper's units),
//! [`Si`] the same values in SI (`value × scale`, computed once by
//! [`crate::config::scenario::Scenario`] whenever the scenario changes). [`KEYS`] lists
//! every key for `dsa-sim keys`, Python's key specs, the docs and the typo hints.
//!
//! The defaults are the *default robot*: PHYSICS-NOTES §3 with the calibration that the
//! estimator in the loop needs (see `docs/physics.md`, "Calibration with the estimator in
//! the loop"), and the calibrated blade-element wing (`wing.model = "blade_element"`,
//! docs/physics.md §14). The lumped wing (`wing.model = "lumped"`) keeps its own keys
//! (`wing.inertia_g_mm2`, `wing.drag_n_mm_s2_per_rad2`): the scenario files of the
//! results derived with it name it.
//!
//! Limits that dsa-core owns (μ, r3, κ, the number of synchronised samples) are dsa-core's
//! constants, not copies.
//!
//! ```
//! use dsa_sim::config::params::{Params, Si, KEY, KEYS};
//! let p = Params::default();
//! assert_eq!(p.estimator.blanking_us, 20.0);
//! assert_eq!(Si::of(&p).estimator.blanking, 20.0 * 1e-6);
//! assert_eq!(KEY.dsa.r3_per_s, "dsa.r3_per_s");
//! assert_eq!(KEYS.len(), 167);
//! ```

use dsa_core::controller::Mode;
use dsa_core::dsa::{Numerator, KAPPA_MAX, MU_MAX, R3_MAX_PER_S};
use dsa_core::estimator::SYNC_MAX_SAMPLES;
use dsa_core::sync_drive::{SyncWaveform, MULTISINE_MAX_TONES};

use crate::config::keys::{choice, declare_keys, int, list, pos, real, word_enum, Choice, TEXT};
use crate::config::units::{DEGREE, GIGA, KILO, MICRO, MILLI, NANO};

word_enum! {
    /// Plant fidelity (`sim.fidelity`).
    Fidelity {
        /// PWM-period average of the motor.
        Averaged = "averaged",
        /// Events at PWM edges and ADC samples, exact RL circuit.
        Switching = "switching",
    }
}

word_enum! {
    /// The averaged fidelity's drive model (`sim.averaged_model`).
    AveragedModel {
        /// Exact RL period average.
        Rl = "rl",
        /// Ideal `|d|(V_s − K_e ω)/R`.
        Ideal = "ideal",
    }
}

word_enum! {
    /// The mode switch event (`sim.switch_mode`).
    SwitchMode {
        /// No switch.
        None = "none",
        /// To self-excited (dSA) drive.
        Async = "async",
        /// To the synchronous drive.
        Sync = "sync",
        /// To off.
        Off = "off",
    }
}

impl SwitchMode {
    /// The controller mode switched to (`None`: no switch).
    #[must_use]
    pub fn mode(self) -> Option<Mode> {
        match self {
            SwitchMode::None => None,
            SwitchMode::Async => Some(Mode::Async),
            SwitchMode::Sync => Some(Mode::Sync),
            SwitchMode::Off => Some(Mode::Off),
        }
    }
}

word_enum! {
    /// The dSA filter discretisation (`dsa.discretization`).
    DsaDiscretization {
        /// Zero-order hold.
        Zoh = "zoh",
        /// Bilinear (Tustin), no prewarping.
        Bilinear = "bilinear",
    }
}

word_enum! {
    /// The duty mapping law (`mapper.mode`).
    MapperMode {
        /// Duty proportional to u.
        Voltage = "voltage",
        /// Shaft torque proportional to u (back-EMF compensated).
        Torque = "torque",
    }
}

word_enum! {
    /// The mapper's on-time compensation of the winding's RL rise
    /// (`mapper.rl_compensation`, docs/physics.md §13).
    RlCompensationMode {
        /// Compensated: the period-average current is the ideal law's.
        On = "on",
        /// The uncompensated mapper, bit for bit.
        Off = "off",
    }
}

word_enum! {
    /// The back-EMF estimator (`estimator.method`).
    EstimatorMethod {
        /// Conversions synchronised to the PWM's coast phase.
        Synchronized = "synchronized",
        /// A free-running ADC clock, PWM-on samples rejected.
        FreeRunning = "free_running",
    }
}

word_enum! {
    /// The volts → rad/s conversion (`calibration.form`).
    CalibrationForm {
        /// `ω = (v − offset) / Ke`.
        Linear = "linear",
        /// Piecewise-linear table.
        Table = "table",
    }
}

word_enum! {
    /// The wing model (`wing.model`).
    WingModel {
        /// Lumped inertia `wing.inertia_g_mm2` and quadratic drag Γ (paper Eq. 1), no lift.
        Lumped = "lumped",
        /// Geometry: blade-element quasi-steady lift and drag, passive pitch
        /// (`plant::blade_element`).
        BladeElement = "blade_element",
    }
}

word_enum! {
    /// The blade-element wing's pitch hinge (`wing.pitch_model`).
    PitchModel {
        /// Quasi-static: the hinge balances the aerodynamic moment at every instant
        /// (`plant::blade_element::QuasiSteady`).
        QuasiStatic = "quasi_static",
        /// Its own second-order dynamics, integrated with the stroke
        /// (`plant::blade_element::PitchDynamics`).
        Dynamic = "dynamic",
    }
}

word_enum! {
    /// The blade-element wing's outline (`wing.planform`).
    WingPlanform {
        /// Half ellipse, widest at the root.
        Elliptic = "elliptic",
        /// Constant chord.
        Rectangular = "rectangular",
    }
}

word_enum! {
    /// How the robot body is held in a trackway run (`trackway.mount`).
    TrackwayMount {
        /// On the vertical rails: it climbs on its lift (paper Fig. 6B).
        Rails = "rails",
        /// Fixed on a load cell: the lift is measured, the body does not move (Fig. S1).
        LoadCell = "load_cell",
    }
}

word_enum! {
    /// The obstacle (`obstacle.mode`).
    ObstacleMode {
        /// No obstacle.
        None = "none",
        /// A rigid obstacle (penalty contact).
        Rigid = "rigid",
    }
}

word_enum! {
    /// The two-wing coupling (`coupling.strings`).
    Strings {
        /// Uncoupled wings.
        None = "none",
        /// Crossed coupling strings.
        Crossed = "crossed",
    }
}

word_enum! {
    /// What the air dampers feel (`damper.model`).
    DamperModel {
        /// Cross-flow drag in the wings' induced flow (momentum theory).
        Induced = "induced",
        /// Cross-flow drag of the body's own motion only (no downwash through the sails).
        CrossFlow = "cross_flow",
        /// No dampers (their mass stays in the parts list).
        None = "none",
    }
}

word_enum! {
    /// The free-flight cage (`cage.layout`, plant/cage.rs).
    CageLayout {
        /// No cage: open air.
        None = "none",
        /// Vertical poles at the vertices of a hexagon (paper Fig. 7E).
        Hexagon = "hexagon",
    }
}

word_enum! {
    /// What a hand catch holds in flight (`flight.catch_holds`).
    CatchHolds {
        /// The body and both wings (the paper's Fig. 1F).
        BodyAndWings = "body_and_wings",
        /// The body only: the wings keep flapping.
        Body = "body",
    }
}

word_enum! {
    /// How the wing yields to a pole (`cage.wing`, plant/cage.rs).
    CageWing {
        /// The spar bends (stiffness falling toward the tip) and the tip slips past a pole.
        Compliant = "compliant",
        /// A rigid wing: the pole is a stiff penalty stop in stroke angle (Fig. 4's obstacle).
        Rigid = "rigid",
    }
}

impl Choice for Mode {
    const WORDS: &'static [&'static str] = &["async", "sync", "off"];
    const ALL: &'static [Mode] = &[Mode::Async, Mode::Sync, Mode::Off];
}

impl Choice for SyncWaveform {
    const WORDS: &'static [&'static str] = &["sine", "chirp", "multisine"];
    const ALL: &'static [SyncWaveform] = &[
        SyncWaveform::Sine,
        SyncWaveform::Chirp,
        SyncWaveform::Multisine,
    ];
}

impl Choice for Numerator {
    const WORDS: &'static [&'static str] = &["peak_normalized", "raw"];
    const ALL: &'static [Numerator] = &[Numerator::PeakNormalized, Numerator::Raw];
}

declare_keys! {
    /// Run settings.
    sim: SimKeys, SimSi, SimNames {
        name: text String = "default_robot", TEXT => name,
            "scenario name, copied into logs (the built-in default robot: default_robot)";
        fidelity: choice Fidelity = "averaged", choice::<Fidelity>() => fidelity,
            "plant fidelity";
        mode: choice Mode = "async", choice::<Mode>() => mode,
            "controller mode for the whole run";
        duration_s: real f64 = 2.0, pos(600.0) => duration,
            "simulated time";
        analysis_window_s: real f64 = 1.0, pos(600.0) => analysis_window,
            "steady-state analysis over the last this many seconds (≤ duration)";
        seed: int u64 = 1, int(0, 9_007_199_254_740_991) => seed,
            "seed of the ADC noise";
        initial_phi_deg: real f64 = 5.0, real(-180.0, 180.0) => initial_phi * DEGREE,
            "initial stroke angle (a small stretch that starts the oscillation)";
        initial_phi_dot_deg_per_s: real f64 = 0.0, real(-1e5, 1e5) => initial_phi_dot * DEGREE,
            "initial stroke velocity";
        averaged_model: choice AveragedModel = "rl", choice::<AveragedModel>() => averaged_model,
            "averaged drive: exact RL period average (rl) or ideal |d|(V_s − K_e ω)/R";
        averaged_step_us: real f64 = 500.0, real(1.0, 5000.0) => averaged_step * MICRO,
            "largest RK4 step of the averaged fidelity (one per PWM period by default)";
        switching_step_us: real f64 = 50.0, real(0.5, 200.0) => switching_step * MICRO,
            "largest RK4 step of the switching fidelity while current flows (the RL current is exact within a step)";
        switch_mode: choice SwitchMode = "none", choice::<SwitchMode>() => switch_mode,
            "event: controller mode after sim.switch_time_s (none: no switch)";
        switch_time_s: real f64 = 0.0, real(0.0, 600.0) => switch_time,
            "event: time of the mode switch";
    }
    /// The wing on the output shaft.
    wing: WingKeys, WingSi, WingNames {
        inertia_g_mm2: real f64 = 600.0, pos(1e6) => inertia * NANO,
            "lumped: wing inertia incl. added mass, on top of the motor's (PHYSICS-NOTES §3, assumed)";
        stiffness_n_mm_per_rad: real f64 = 12.9, real(0.0, 1e4) => stiffness * MILLI,
            "parallel spring k (paper 12.9 N·mm/deg read as N·mm/rad, PHYSICS-NOTES §1)";
        drag_n_mm_s2_per_rad2: real f64 = 4.93e-4, real(0.0, 100.0) => drag * MILLI,
            "lumped: quadratic aero drag Γ (PHYSICS-NOTES §3, calibrated)";
        cut_fraction: real f64 = 0.0, real(0.0, 0.95) => cut_fraction,
            "wing damage: fraction c of the span cut off; lumped: wing inertia × (1−c)³, drag × (1−c)⁴ (uniform chord); blade_element: the outer blade elements removed";
        stop_deg: real f64 = 110.0, real(5.0, 180.0) => stop_angle * DEGREE,
            "stroke stop angle |φ| (hinge/connector limit)";
        stop_stiffness_n_mm_per_rad: real f64 = 1e4, real(0.0, 1e6) => stop_stiffness * MILLI,
            "stroke stop contact stiffness";
        stop_damping_n_mm_s_per_rad: real f64 = 1.0, real(0.0, 1e4) => stop_damping * MILLI,
            "stroke stop contact damping";
        model: choice WingModel = "blade_element", choice::<WingModel>() => model,
            "wing model: blade_element (the default robot: geometry, quasi-steady lift and drag, passive pitch; docs/physics.md §14) or lumped (inertia_g_mm2, drag Γ, no lift: the wing of the Fig. 3–5 and Fig. 6C,D lumped results)";
        planform: choice WingPlanform = "elliptic", choice::<WingPlanform>() => planform,
            "blade_element: outline (half ellipse widest at the root, or rectangle)";
        span_mm: real f64 = 70.0, pos(1000.0) => length * MILLI,
            "blade_element: one wing's length, root hinge to tip (robot span 155 mm = 2 × (root offset + length), PHYSICS-NOTES §6)";
        root_offset_mm: real f64 = 7.5, real(0.0, 1000.0) => root_offset * MILLI,
            "blade_element: stroke axis to the wing root (PHYSICS-NOTES §6)";
        chord_mm: real f64 = 35.5, pos(1000.0) => chord * MILLI,
            "blade_element: largest chord (calibrated: 91.2 mN lift, docs/physics.md §14)";
        membrane_g_per_m2: real f64 = 94.0, real(0.0, 1e5) => membrane_density * MILLI,
            "blade_element: membrane areal density σ (fiberglass + PET + adhesive laminate, paper Methods)";
        spar_g_per_m: real f64 = 1.0, real(0.0, 1e5) => spar_density * MILLI,
            "blade_element: leading-edge spar linear density λ (carbon fibre)";
        hub_inertia_g_mm2: real f64 = 22.0, real(0.0, 1e6) => hub_inertia * NANO,
            "blade_element: connector and hinge inertia, never cut (541 + 22 g·mm² give the paper's 24.1 Hz, PHYSICS-NOTES §1)";
        hinge_stiffness_n_mm_per_rad: real f64 = 1.0, real(0.0, 1e4) => hinge_stiffness * MILLI,
            "blade_element: passive pitch flexure stiffness k_h (quasi-static pitch)";
        pitch_stop_deg: real f64 = 45.0, real(0.0, 89.0) => pitch_stop * DEGREE,
            "blade_element: pitch stop ±θ_max (paper: ±45°)";
        air_density_kg_m3: real f64 = 1.2, real(0.0, 10.0) => air_density,
            "blade_element: air density ρ";
        elements: int u32 = 400, int(1, 100_000) => elements,
            "blade_element: blade elements over the remaining length (midpoint rule)";
        hinge_viscous_n_mm_s_per_rad: real f64 = 0.035, real(0.0, 100.0) => hinge_viscous * MILLI,
            "blade_element: hinge/connector viscous loss on the stroke, added to motor.viscous (the lumped Γ held it implicitly)";
        hinge_coulomb_n_mm: real f64 = 0.0, real(0.0, 100.0) => hinge_coulomb * MILLI,
            "blade_element: hinge/connector Coulomb loss on the stroke, added to motor.coulomb";
        pitch_model: choice PitchModel = "quasi_static", choice::<PitchModel>() => pitch_model,
            "blade_element: passive pitch quasi_static (hinge balance at every instant) or dynamic (pitch inertia, hinge, aero and inertial moments; docs/physics.md §14)";
        pitch_damping_n_mm_s_per_rad: real f64 = 1.4e-4, real(0.0, 100.0) => pitch_damping * MILLI,
            "blade_element, dynamic pitch: flexure damping c_h (PET loss factor ≈ 0.016 at the 18.6 Hz pitch mode, docs/physics.md §14)";
        pitch_stop_stiffness_n_mm_per_rad: real f64 = 50.0, real(0.0, 1e5) => pitch_stop_stiffness * MILLI,
            "blade_element, dynamic pitch: ±θ_max stop contact stiffness (chosen: 1.8° past the stop at 200 rad/s stroke speed)";
        pitch_stop_damping_n_mm_s_per_rad: real f64 = 0.06, real(0.0, 1e3) => pitch_stop_damping * MILLI,
            "blade_element, dynamic pitch: stop contact damping (chosen: damping ratio ≈ 0.5 on the stop)";
    }
    /// The DC motor and gearbox.
    motor: MotorKeys, MotorSi, MotorNames {
        resistance_ohm: real f64 = 9.0, real(0.01, 1e4) => resistance,
            "winding + wiring resistance (PHYSICS-NOTES §3, calibrated)";
        inductance_uh: real f64 = 200.0, real(1.0, 1e5) => inductance * MICRO ["motor.inductance_h"],
            "winding inductance (L/R ≈ 22 µs; PHYSICS-NOTES §3 estimate)";
        ke_v_s_per_rad: real f64 = 0.0157, real(1e-5, 10.0) => ke,
            "back-EMF constant at the output shaft (paper Methods)";
        kt_n_mm_per_a: real f64 = 15.7, real(1e-3, 1e4) => kt * MILLI ["motor.kt_n_m_per_a"],
            "torque constant at the output shaft (= Ke in SI)";
        gear_ratio: real f64 = 26.0, real(1.0, 1e4) => gear_ratio,
            "gear ratio (Pololu 26:1); rotor speed = ratio × stroke speed";
        inertia_g_mm2: real f64 = 541.0, real(0.0, 1e6) => inertia * NANO,
            "motor + gearbox inertia reflected to the output (paper, Fig. S2)";
        viscous_n_mm_s_per_rad: real f64 = 0.015, real(0.0, 100.0) => viscous * MILLI,
            "gearbox viscous friction b (PHYSICS-NOTES §3, assumed)";
        coulomb_n_mm: real f64 = 0.0, real(0.0, 100.0) => coulomb * MILLI,
            "gearbox Coulomb friction (tanh-regularised)";
        gear_mesh_loss: real f64 = 0.0, real(0.0, 0.9) => gear_mesh_loss,
            "blade_element: gear mesh friction ε, a Coulomb-like loss ε·|τ_motor| opposing the stroke (1 − ε = mesh efficiency; docs/physics.md §14)";
    }
    /// The H-bridge.
    bridge: BridgeKeys, BridgeSi, BridgeNames {
        supply_v: real f64 = 15.0, real(1.0, 60.0) => supply,
            "H-bridge supply (paper: 15 V)";
        diode_drop_v: real f64 = 0.8, real(0.0, 3.0) => diode_drop,
            "body-diode drop at the winding current";
        float_diode_drop_v: real f64 = 0.4, real(0.0, 3.0) => float_diode_drop,
            "body-diode drop at the divider current (floating terminals)";
    }
    /// The ADC and the terminal dividers.
    adc: AdcKeys, AdcSi, AdcNames {
        bits: int u32 = 12, int(6, 24) => bits,
            "converter resolution";
        vref_v: real f64 = 3.3, pos(10.0) => vref,
            "converter full scale";
        divider_ratio: real f64 = 0.18, real(0.001, 1.0) => divider_ratio,
            "terminal divider ratio R2/(R1+R2) (15.8 V → 2.9 V at the pin)";
        divider_reference_v: real f64 = 0.3, real(0.0, 3.0) => divider_reference,
            "voltage the bottom of each divider returns to";
        noise_mv: real f64 = 0.8, real(0.0, 1000.0) => noise_rms * MILLI,
            "RMS noise at the ADC pin (≈ 1 LSB)";
        free_running_hz: real f64 = 10_000.0, real(100.0, 1e7) => free_running_rate ["estimator.sample_rate_hz"],
            "free-running sample rate (paper DAQ: 10 kHz)";
        free_running_phase_us: real f64 = 37.0, real(0.0, 1e6) => free_running_phase * MICRO,
            "free-running clock: time of the first sample";
    }
    /// The control loop.
    control: ControlKeys, ControlSi, ControlNames {
        pwm_hz: real f64 = 2000.0, real(100.0, 50_000.0) => pwm_frequency,
            "PWM = control rate (paper: 2 kHz)";
        max_stale_periods: int u16 = 8, int(1, 10_000) => max_stale_periods,
            "periods without an estimate before EstimateLost";
        supply_min_v: real f64 = 6.0, real(0.0, 1000.0) => supply_min,
            "accepted supply window, low end";
        supply_max_v: real f64 = 20.0, real(0.0, 1000.0) => supply_max,
            "accepted supply window, high end";
    }
    /// Delayed stretch activation.
    dsa: DsaKeys, DsaSi, DsaNames {
        mu: real f64 = 125.0, real(0.0, MU_MAX as f64) => mu,
            "actuation gain μ (paper: 125)";
        r3_per_s: real f64 = 60.0, pos(R3_MAX_PER_S as f64) => r3,
            "tension onset rate r3 (paper: 60 s⁻¹)";
        kappa: real f64 = 0.5, pos(KAPPA_MAX as f64) => kappa,
            "κ = r4/r3 (not in the paper; PHYSICS-NOTES §2)";
        numerator: choice Numerator = "peak_normalized", choice::<Numerator>() => numerator,
            "dSA numerator form (PHYSICS-NOTES §2)";
        discretization: choice DsaDiscretization = "zoh", choice::<DsaDiscretization>() => discretization,
            "dSA filter discretisation";
    }
    /// The duty mapper.
    mapper: MapperKeys, MapperSi, MapperNames {
        mode: choice MapperMode = "voltage", choice::<MapperMode>() => mode,
            "u = μ τ_D → duty law";
        gain_per_unit: real f64 = 1.0 / 150.0, real(-1e3, 1e3) => gain_per_unit,
            "voltage mapping: duty per unit of u (1/150, PHYSICS-NOTES §3)";
        torque_per_unit_n_mm: real f64 = 0.1, real(-1e5, 1e5) => torque_per_unit * MILLI ["mapper.torque_per_unit_n_m"],
            "torque mapping: shaft torque per unit of u";
        duty_max: real f64 = 0.7, pos(0.999) => duty_max,
            "duty limit (paper: 0.7)";
        deadband: real f64 = 0.0, real(0.0, 0.999) => deadband,
            "duties below this coast";
        rl_compensation: choice RlCompensationMode = "on", choice::<RlCompensationMode>() => rl_compensation,
            "on-time compensation of the winding's RL rise from the configured motor.resistance_ohm, motor.inductance_uh, calibration.ke_v_s_per_rad, bridge.diode_drop_v (off: the uncompensated mapper; docs/physics.md §14)";
    }
    /// The back-EMF estimator.
    estimator: EstimatorKeys, EstimatorSi, EstimatorNames {
        method: choice EstimatorMethod = "synchronized", choice::<EstimatorMethod>() => method,
            "back-EMF estimator";
        blanking_us: real f64 = 20.0, real(0.0, 1e4) => blanking * MICRO ["estimator.blanking_s"],
            "synchronised: delay after the ON→COAST edge";
        samples: int u8 = 4, int(1, SYNC_MAX_SAMPLES as i64) => samples,
            "synchronised: conversions per period";
        spacing_us: real f64 = 5.0, real(0.0, 1e4) => spacing * MICRO ["estimator.spacing_s"],
            "synchronised: spacing of the conversions";
        guard_us: real f64 = 10.0, real(0.0, 1e4) => guard * MICRO ["estimator.guard_s"],
            "synchronised: time kept free before the period end";
        reject_above_v: real f64 = 8.0, pos(100.0) => reject_above,
            "synchronised: readings above this are not back-EMF";
        on_threshold_v: real f64 = 8.0, pos(100.0) => on_threshold,
            "free-running: samples above this are PWM-on (paper: 8 V)";
        max_gap_us: real f64 = 1500.0, real(1.0, 1e6) => max_gap * MICRO ["estimator.max_gap_s"],
            "free-running: longest hold before the estimate is invalid";
    }
    /// The volts → rad/s calibration the controller uses.
    calibration: CalibrationKeys, CalibrationSi, CalibrationNames {
        form: choice CalibrationForm = "linear", choice::<CalibrationForm>() => form,
            "volts → rad/s conversion the controller uses";
        ke_v_s_per_rad: real f64 = 0.0157, real(1e-6, 10.0) => ke,
            "linear calibration: Ke the controller assumes";
        offset_v: real f64 = 0.0, real(-5.0, 5.0) => offset,
            "linear calibration: reading at zero speed";
        table_volts: list Vec<f64> = [], list(-100.0, 100.0) => table_volts ["calibration.table", "calibration.table.volts"],
            "table calibration: differential volts (strictly increasing, 2–16 points)";
        table_omega_rad_s: list Vec<f64> = [], list(-1e5, 1e5) => table_omega ["calibration.table.omega_rad_s"],
            "table calibration: speeds (non-decreasing), same length as table_volts";
    }
    /// The synchronous drive.
    sync: SyncKeys, SyncSi, SyncNames {
        amplitude: real f64 = 0.7, real(0.0, 1.0) => amplitude,
            "synchronous drive duty amplitude (paper: 0.7)";
        frequency_hz: real f64 = 22.0, real(0.0, 1000.0) => frequency,
            "synchronous drive frequency";
        phase_deg: real f64 = 0.0, real(-36_000.0, 36_000.0) => phase * DEGREE ["sync.phase_rad"],
            "synchronous drive phase";
        waveform: choice SyncWaveform = "sine", choice::<SyncWaveform>() => waveform,
            "synchronous drive waveform: sine at sync.frequency_hz, or a broadband chirp / multisine over the band (the excitation of dsa-sim identify)";
        band_start_hz: real f64 = 5.0, real(0.0, 1000.0) => band_start,
            "chirp / multisine: first (lowest) frequency of the band";
        band_end_hz: real f64 = 40.0, real(0.0, 1000.0) => band_end,
            "chirp / multisine: last (highest) frequency of the band";
        chirp_duration_s: real f64 = 4.0, pos(1e4) => chirp_duration,
            "chirp: duration of one linear sweep over the band (then it restarts)";
        multisine_tones: int u8 = 12, int(1, MULTISINE_MAX_TONES as i64) => multisine_tones,
            "multisine: number of Schroeder-phased tones spread evenly over the band (RMS duty = sync.amplitude/√2)";
    }
    /// The obstacle of paper Fig. 4.
    obstacle: ObstacleKeys, ObstacleSi, ObstacleNames {
        mode: choice ObstacleMode = "none", choice::<ObstacleMode>() => mode,
            "rigid obstacle in the stroke path (penalty contact, contact.rs)";
        angle_deg: real f64 = 22.5, real(-90.0, 110.0) => angle * DEGREE,
            "obstacle angle φ*; blocks φ > φ* (negative: past the neutral position)";
        t_on_s: real f64 = 0.0, real(0.0, 600.0) => t_on,
            "event: time the obstacle is put in place";
        t_off_s: real f64 = 600.0, real(0.0, 600.0) => t_off,
            "event: time the obstacle is removed (> obstacle.t_on_s)";
        stiffness_n_mm_per_rad: real f64 = 1e5, pos(1e8) => stiffness * MILLI,
            "contact stiffness k_o (< 1° penetration at the nominal impact speed)";
        damping_n_mm_s_per_rad: real f64 = 25.0, real(0.0, 1e6) => damping * MILLI,
            "contact damping c_o (ζ ≈ 1.2 at the default inertia: a plastic impact, no rebound)";
        lever_arm_mm: real f64 = 50.0, pos(1000.0) => lever_arm * MILLI,
            "distance from the stroke axis to the contact point (force = torque / arm)";
    }
    /// A hand catch (issue 9): the wing (for `pair`, both wings) held at its angle.
    catch: CatchKeys, CatchSi, CatchNames {
        t_on_s: real f64 = 600.0, real(0.0, 600.0) => t_on,
            "event: time the wing is caught and held at its current angle (600: no catch)";
        t_off_s: real f64 = 600.0, real(0.0, 600.0) => t_off,
            "event: time the wing is released (> catch.t_on_s)";
        stiffness_n_mm_per_rad: real f64 = 1000.0, pos(1e6) => stiffness * MILLI,
            "stiffness k_h of the compliant hold about the caught angle (plant/hold.rs)";
        damping_n_mm_s_per_rad: real f64 = 2.0, real(0.0, 1e4) => damping * MILLI,
            "damping c_h of the hold (ζ ≈ 0.9 at the default 1141 g·mm²: no rebound)";
    }
    /// The force sensor's filter.
    sensor: SensorKeys, SensorSi, SensorNames {
        passband_hz: real f64 = 24.0, pos(1e4) => passband,
            "Kaiser FIR passband edge (paper: 24 Hz)";
        stopband_db: real f64 = 60.0, real(21.0, 200.0) => stopband_db,
            "Kaiser FIR stopband attenuation (paper: 60 dB)";
        steepness: real f64 = 0.85, pos(0.999) => steepness,
            "transition width Δf = (1 − steepness)(f_s/2 − f_p) (MATLAB lowpass default 0.85)";
    }
    /// Two wings (paper Fig. 5).
    coupling: CouplingKeys, CouplingSi, CouplingNames {
        strings: choice Strings = "crossed", choice::<Strings>() => strings,
            "two-wing runs: crossed coupling strings or uncoupled wings";
        arm_mm: real f64 = 5.0, pos(100.0) => arm * MILLI,
            "connector arm d (paper Table S1 not available; chosen, docs/physics.md §10)";
        half_spacing_mm: real f64 = 10.0, pos(1000.0) => half_spacing * MILLI,
            "half the shaft spacing L (chosen, docs/physics.md §10)";
        stiffness_n_per_mm: real f64 = 0.2, real(0.0, 1e4) => stiffness * KILO,
            "string stiffness k_c (chosen, docs/physics.md §10)";
        damping_n_s_per_mm: real f64 = 0.002, real(0.0, 100.0) => damping * KILO,
            "string damping c_c while taut (elastic-cord hysteresis; chosen, docs/physics.md §10)";
        inertia_ratio: real f64 = 1.0, real(0.1, 10.0) => inertia_ratio,
            "I1/I2: left wing's total inertia over the right's (the right keeps the scenario's)";
        phase_offset_deg: real f64 = 60.0, real(-360.0, 360.0) => phase_offset * DEGREE,
            "right wing's synchronous-drive phase minus the left's (paper: π/3)";
    }
    /// The vertical trackway of paper Fig. 6A,B (`dsa-sim trackway`).
    trackway: TrackwayKeys, TrackwaySi, TrackwayNames {
        mount: choice TrackwayMount = "rails", choice::<TrackwayMount>() => mount,
            "body on the vertical rails, or fixed on a load cell (lift measurement)";
        body_mass_g: real f64 = 5.0, pos(1000.0) => mass * MILLI,
            "robot mass, wings and motors included (paper: 5 g)";
        top_mm: real f64 = 120.0, pos(10_000.0) => top * MILLI,
            "height of the trackway's top stop above the floor (paper: 120 mm)";
        rail_friction_mn: real f64 = 2.0, real(0.0, 1e4) => friction * MILLI,
            "Coulomb friction of the body on the two carbon guide rods (chosen, docs/physics.md §15)";
        rail_damping_n_s_per_m: real f64 = 0.02, real(0.0, 100.0) => damping,
            "viscous drag of the body on the rails and in the air (chosen, docs/physics.md §15)";
        tether_g_per_m: real f64 = 0.25, real(0.0, 1e4) => tether_density * MILLI,
            "tether linear density (4 × 39 AWG copper: 4 × 0.057 g/m + insulation, paper Methods)";
        tether_stiffness_mn_per_mm: real f64 = 0.25, real(0.0, 1e4) => tether_stiffness,
            "tether bending stiffness pulling the robot to the floor (chosen, docs/physics.md §15)";
    }
    /// The free-flying robot's parts list (`dsa-sim fly`, docs/freeflight.md).
    body: BodyKeys, BodySi, BodyNames {
        chassis_g: real f64 = 1.3, pos(1000.0) => chassis_mass * MILLI,
            "chassis frame + electronics, a box at the chassis centre (chosen: the parts sum to the paper's 5 g)";
        chassis_width_mm: real f64 = 20.0, pos(1000.0) => chassis_width * MILLI,
            "chassis box edge along body y, shaft to shaft (PHYSICS-NOTES §6)";
        chassis_depth_mm: real f64 = 15.0, pos(1000.0) => chassis_depth * MILLI,
            "chassis box edge along body x, front to back (PHYSICS-NOTES §6)";
        chassis_height_mm: real f64 = 20.0, pos(1000.0) => chassis_height * MILLI,
            "chassis box edge along body z (PHYSICS-NOTES §6)";
        motor_g: real f64 = 1.25, pos(1000.0) => motor_mass * MILLI,
            "one gearmotor, a point at its shaft on the chassis mid-plane (paper: Pololu 26:1, 1.25 g)";
        spine_g: real f64 = 0.3, real(0.0, 1000.0) => spine_mass * MILLI,
            "carbon spine along body z over body.height_mm, carrying the dampers (PHYSICS-NOTES §6)";
        height_mm: real f64 = 200.0, pos(10_000.0) => height * MILLI,
            "total robot height, damper tip to damper tip (paper: 200 mm)";
        stroke_plane_mm: real f64 = 15.0, real(-1000.0, 1000.0) => stroke_plane * MILLI,
            "height of the wings' stroke plane (the hinges) above the chassis centre (PHYSICS-NOTES §6)";
    }
    /// The two air dampers above and below the chassis (docs/freeflight.md).
    damper: DamperKeys, DamperSi, DamperNames {
        model: choice DamperModel = "induced", choice::<DamperModel>() => model,
            "cross-flow drag in the wings' induced flow (induced), of the body's own motion only (cross_flow), or none";
        mass_g: real f64 = 0.2, real(0.0, 1000.0) => mass * MILLI,
            "one damper (two crossed sails), a point at its centre (PHYSICS-NOTES §6)";
        offset_mm: real f64 = 70.0, real(0.0, 10_000.0) => offset * MILLI,
            "distance of each damper's centre above / below the chassis centre (PHYSICS-NOTES §6)";
        sail_width_mm: real f64 = 40.0, pos(1000.0) => sail_width * MILLI,
            "width of one sail (PHYSICS-NOTES §6)";
        sail_height_mm: real f64 = 60.0, pos(1000.0) => sail_height * MILLI,
            "height of one sail (PHYSICS-NOTES §6; 2 × (70 + 30) = the paper's 200 mm)";
        normal_coefficient: real f64 = 1.17, real(0.0, 10.0) => normal_coefficient,
            "sail normal-force coefficient C_N (flat plate normal to the flow, Hoerner 1965)";
        disk_stroke_deg: real f64 = 140.0, real(1.0, 360.0) => disk_stroke * DEGREE,
            "stroke (peak to peak) of the actuator disk A_d = Φ R² whose downwash v_i = √(T/2ρA_d) flows through the sails (2 × the nominal 70° amplitude)";
        wake_fraction: real f64 = 0.25, real(0.0, 2.0) => wake_fraction,
            "induced velocity on the body axis over the disk mean v_i (the wings sweep sectors beside the body, none within 17.5 mm of the axis; docs/freeflight.md)";
        inflow_lag_ms: real f64 = 40.0, real(0.0, 10_000.0) => inflow_lag * MILLI,
            "time constant of the downwash following the thrust (the wake's travel to the lower damper, 85 mm at ≈ 2 m/s)";
    }
    /// One free flight (`dsa-sim fly`, docs/freeflight.md).
    flight: FlightKeys, FlightSi, FlightNames {
        release_s: real f64 = 0.5, real(0.0, 600.0) => release,
            "the body is held at its release pose until this time while the wings start (dSA builds up in ≈ 0.3 s, docs/physics.md §15)";
        duration_s: real f64 = 4.0, pos(600.0) => duration,
            "flight time after the release (paper: airborne for 4 s); the run lasts flight.release_s + this";
        top_height_mm: real f64 = 300.0, pos(100_000.0) => top_height * MILLI,
            "rise of the centre of mass above its release height that counts as the top (chosen, docs/freeflight.md)";
        tip_over_deg: real f64 = 60.0, real(1.0, 180.0) => tip_over * DEGREE,
            "tilt beyond which the flight is a tip-over (1.8 × weight of lift holds the weight up to 56°)";
        escape_radius_mm: real f64 = 1000.0, pos(100_000.0) => escape_radius * MILLI,
            "horizontal distance from the cage centre beyond which the robot has escaped";
        sinking_after_s: real f64 = 1.0, real(0.0, 600.0) => sinking_after,
            "after the release, the time from which being below the release height is sinking";
        body_substeps: int u32 = 1, int(1, 1000) => body_substeps,
            "6-DoF body steps per PWM period, under the period's forces (the dt-halving check)";
        catch_holds: choice CatchHolds = "body_and_wings", choice::<CatchHolds>() => catch_holds,
            "what the catch.* event holds in flight: the body and both wings, or the body alone";
        tether_g_per_m: real f64 = 0.0, real(0.0, 1e4) => tether_density * MILLI,
            "flight tether's linear density, hanging vertically from its attach point to the floor (0: untethered; paper Methods: 4 × 39 AWG, ≈ 0.25 g/m; docs/freeflight.md \"Open-air attitude\")";
        tether_stiffness_mn_per_mm: real f64 = 0.0, real(0.0, 1e4) => tether_stiffness,
            "flight tether's pull per height of its attach point above the floor, beyond its weight (0: a limp wire; the trackway's value is 0.25)";
        tether_attach_mm: real f64 = -100.0, real(-10_000.0, 10_000.0) => tether_attach * MILLI,
            "where the tether leaves the body, along body z from the chassis centre (−100: the spine's lower end)";
    }
    /// The randomised releases of `dsa-sim trials` (paper Fig. 7F–H; docs/freeflight.md
    /// "Trials"): trial `i` of seed `sim.seed` draws its release from these spreads.
    trials: TrialsKeys, TrialsSi, TrialsNames {
        yaw_sector_deg: real f64 = 60.0, pos(360.0) => yaw_sector * DEGREE,
            "release yaw uniform over [0, this): the hexagonal cage repeats every 60° (paper Fig. 7E), so 60° covers every orientation of the robot among the poles";
        offset_radius_mm: real f64 = 10.0, real(0.0, 1000.0) => offset_radius * MILLI,
            "release x/y uniform over a disk of this radius about the cage axis (chosen: a hand release near the centre; the paper says only \"released from the bottom of the cage\")";
        tilt_sd_deg: real f64 = 2.0, real(0.0, 30.0) => tilt_sd * DEGREE,
            "release roll and pitch each normal with this standard deviation (chosen: a hand-held release, docs/freeflight.md \"Trials\")";
    }
    /// The free-flight cage of paper Fig. 7E and the wing–pole contact (plant/cage.rs,
    /// docs/freeflight.md "Cage and wing–pole contact").
    cage: CageKeys, CageSi, CageNames {
        layout: choice CageLayout = "none", choice::<CageLayout>() => layout,
            "none (open air) or hexagon: vertical poles at the vertices of a hexagon around the origin (paper Fig. 7E)";
        spacing_mm: real f64 = 95.0, pos(10_000.0) => spacing * MILLI,
            "face-to-face distance of the hexagon (paper: 9.5 cm, 60 % of the 155 mm span)";
        pole_diameter_mm: real f64 = 3.0, pos(100.0) => pole_diameter * MILLI,
            "pole diameter (not in the paper; chosen: a 3 mm carbon rod)";
        height_mm: real f64 = 300.0, pos(100_000.0) => height * MILLI,
            "pole height = the cage's open top above the floor (not in the paper; chosen, docs/freeflight.md)";
        yaw_deg: real f64 = 0.0, real(-360.0, 360.0) => yaw * DEGREE,
            "azimuth of the first pole from the world x axis";
        contact_stiffness_n_per_mm: real f64 = 40.0, pos(1e6) => contact_stiffness * KILO,
            "local penalty stiffness of a contact with a pole (Fig. 4's obstacle stiffness at its 50 mm lever arm)";
        contact_damping_n_s_per_m: real f64 = 10.0, real(0.0, 1e5) => contact_damping,
            "local contact damping (Fig. 4's obstacle damping at its 50 mm lever arm)";
        friction: real f64 = 0.3, real(0.0, 2.0) => friction,
            "Coulomb friction coefficient, wing and body on a pole (carbon on carbon, chosen)";
        slide_speed_mm_per_s: real f64 = 10.0, pos(1e5) => slide_speed * MILLI,
            "sliding speed of the tanh regularisation of Coulomb friction";
        wing: choice CageWing = "compliant", choice::<CageWing>() => wing,
            "wing–pole contact: compliant (spar bending, tip slip) or rigid (a stiff stop)";
        spar_diameter_mm: real f64 = 0.9, pos(20.0) => spar_diameter * MILLI,
            "leading-edge spar, solid carbon rod (0.9 mm at 1550 kg/m³ = wing.spar_g_per_m's 1 g/m)";
        spar_modulus_gpa: real f64 = 110.0, pos(1e4) => spar_modulus * GIGA,
            "spar Young's modulus (pultruded unidirectional carbon rod, ≈ 110 GPa)";
        body_radius_mm: real f64 = 20.0, pos(1000.0) => body_radius * MILLI,
            "body–pole contact: radius of the body's capsule (the dampers' 40 mm sails, PHYSICS-NOTES §6)";
        body_below_mm: real f64 = 100.0, real(0.0, 1000.0) => body_below * MILLI,
            "body–pole contact: capsule axis from the CoM down to the bottom (200 mm body, PHYSICS-NOTES §6)";
        body_above_mm: real f64 = 100.0, real(0.0, 1000.0) => body_above * MILLI,
            "body–pole contact: capsule axis from the CoM up to the top";
    }
}

/// The spec of a key, if it exists.
#[must_use]
pub fn spec(key: &str) -> Option<&'static crate::config::keys::KeySpec> {
    KEYS.iter().find(|s| s.key == key)
}
