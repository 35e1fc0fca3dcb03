//! MCAP logs that Foxglove opens and plots without plugins.
//!
//! JSON messages with a JSON Schema per channel, zstd-compressed chunks, one topic per
//! signal group per wing, one scalar field per signal (so every signal plots as its own
//! series), log and publish time = simulated time in ns from the run start, and the
//! scenario (every key) plus the run summary as MCAP metadata records. Topics and fields
//! are listed in `docs/mcap.md` and in [`TOPICS`].
//!
//! Each topic's message is declared once (`messages!`: [`StateMsg`], [`EstimateMsg`], …):
//! a struct of numbers, serialised by serde_json in field order, whose field list gives
//! [`TOPICS`] and the JSON Schema (also serialised by serde). The values come from the
//! run's column-list rows ([`crate::sim::trace::TraceRow`], [`crate::sim::trace::SampleRow`]).
//!
//! **Number format kept.** serde_json would write `1.0` where the logs have always had `1`,
//! and `1e-7` where they have `0.0000001`; the messages go through serde_json with a
//! formatter that writes every number with Rust's `Display` (the hand-written writer's
//! `format!("{x}")`). Non-finite values are `null`, which serde_json does itself and
//! Foxglove's Plot panel leaves out of the series (a gap); the schema says so: every field
//! is `{"type":["number","null"]}`. The tests below compare both against the hand-written
//! writer.
//!
//! The header's profile is [`PROFILE`] (`dsa-wing`): not one of MCAP's well-known profiles
//! (`ros1`, `ros2`, …), a name for the conventions of `docs/mcap.md` (JSON messages with
//! a JSON Schema, topic names, log time = simulated time); the library field names the
//! writer and its version.
//!
//! The file is written to `<path>.partial` and renamed to `<path>` only after the summary
//! section is complete, so a file at `<path>` is always a finished log.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;
use std::path::Path;

use mcap::records::{MessageHeader, Metadata};
use mcap::{Compression, WriteOptions};
use serde::Serialize;

use crate::config::scenario::Value;
use crate::config::units::to_deg;
use crate::error::SimError;
use crate::io::atomic::{write_atomic_with, Partial};
use crate::sim::trace::{SampleRow, TraceRow};
use crate::sim::Run;
use crate::studies::flight::FlightRun;
use crate::studies::pair::PairRun;
use crate::studies::trackway::TrackwayRun;

/// Wing name used in topic names (one wing per run for now).
pub const WING: &str = "wing0";

/// serde_json's output with Rust's `Display` for every number: `1` for 1.0 (serde_json:
/// `1.0`), `0.0000001` for 1e-7 (serde_json: `1e-7`), `-0` for −0.0. serde_json itself
/// writes a non-finite number as `null` (before it reaches the formatter), which is what
/// Foxglove shows as a gap. Kept so that the logs stay byte for byte what they were when
/// the messages were assembled by hand with `format!("{x}")`.
struct DisplayNumbers;

impl serde_json::ser::Formatter for DisplayNumbers {
    fn write_f64<W: ?Sized + std::io::Write>(&mut self, w: &mut W, x: f64) -> std::io::Result<()> {
        write!(w, "{x}")
    }

    fn write_f32<W: ?Sized + std::io::Write>(&mut self, w: &mut W, x: f32) -> std::io::Result<()> {
        write!(w, "{x}")
    }
}

/// Appends `value` as compact JSON with [`DisplayNumbers`] to `out`.
pub(crate) fn to_json<T: Serialize + ?Sized>(value: &T, out: &mut Vec<u8>) {
    let mut ser = serde_json::Serializer::with_formatter(out, DisplayNumbers);
    // Writing into a Vec cannot fail, and every message and schema serialises.
    value
        .serialize(&mut ser)
        .expect("a JSON message serialises");
}

/// Declares the JSON message of each topic once: a struct of numbers (serialised in
/// field order), its field list and its schema name; [`schema`] derives the JSON Schema
/// from the field list.
macro_rules! messages {
    ($(
        $(#[doc = $doc:literal])+
        $name:ident = $group:literal { $( $(#[doc = $fdoc:literal])+ $field:ident, )+ }
    )+) => {
        $(
            $(#[doc = $doc])+
            #[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
            pub struct $name {
                $( $(#[doc = $fdoc])+ pub $field: f64, )+
            }

            impl $name {
                /// Topic group (`/<wing>/<group>`; schema `dsa_wing.<group>`).
                pub const GROUP: &'static str = $group;
                /// Field names, in message order.
                pub const FIELDS: &'static [&'static str] = &[$(stringify!($field)),+];
            }
        )+
    };
}

messages! {
    /// `/<wing>/state`, per period: the true stroke.
    StateMsg = "state" {
        /// φ (°).
        phi_deg,
        /// φ' (°/s).
        phi_dot_deg_s,
        /// φ (rad).
        phi_rad,
        /// φ' (rad/s).
        phi_dot_rad_s,
    }
    /// `/<wing>/terminals`, per ADC sample.
    TerminalsMsg = "terminals" {
        /// OUT1 as read (V).
        v1_v,
        /// OUT2 as read (V).
        v2_v,
        /// OUT1 − OUT2 (V).
        v_diff_v,
        /// True velocity at the instant (rad/s).
        omega_true_rad_s,
    }
    /// `/<wing>/estimate`, per period: the back-EMF estimate against the truth.
    EstimateMsg = "estimate" {
        /// Estimate (rad/s).
        omega_est_rad_s,
        /// 1 if fresh.
        valid,
        /// True velocity at the tick (rad/s).
        omega_true_rad_s,
        /// Estimate − true (rad/s).
        error_rad_s,
    }
    /// `/<wing>/dsa`, per period.
    DsaMsg = "dsa" {
        /// dSA activation τ_D.
        tau_d,
        /// μ τ_D.
        u,
    }
    /// `/<wing>/drive`, per period.
    DriveMsg = "drive" {
        /// Signed duty of the period.
        duty,
        /// 0 coast, 1 forward, 2 reverse, 3 brake.
        bridge_mode,
        /// Fault bits of the tick.
        fault,
    }
    /// `/<wing>/motor`, per period.
    MotorMsg = "motor" {
        /// Period-mean current (A).
        current_a,
        /// Current at the period end (A).
        current_end_a,
        /// `K_t` × mean current (N·mm).
        torque_n_mm,
    }
    /// `/<wing>/contact`, per period, runs with an obstacle only.
    ContactMsg = "contact" {
        /// Filtered sensor force (N).
        force_n,
        /// Unfiltered (N).
        force_raw_n,
        /// Contact torque on the shaft (N·mm).
        torque_n_mm,
    }
    /// `/coupling/strings`, per period, coupled two-wing runs only.
    StringsMsg = "coupling_strings" {
        /// Stretch of string 1 (mm).
        stretch1_mm,
        /// Stretch of string 2 (mm).
        stretch2_mm,
        /// String torque on the left wing (N·mm).
        torque_left_n_mm,
        /// On the right wing (N·mm).
        torque_right_n_mm,
    }
    /// `/<wing>/aero`, per period, trackway runs (blade-element wing) only.
    AeroMsg = "aero" {
        /// The wing's lift, mean over the period (mN).
        lift_mn,
        /// Passive pitch at the period end (°, signed with the stroke velocity).
        pitch_deg,
    }
    /// `/flight/body`, per period, flight runs only (world frame, z up; attitude as
    /// roll/pitch/yaw with `R = R_z(yaw) R_y(pitch) R_x(roll)`).
    FlightBodyMsg = "flight_body" {
        /// Centre of mass, world x (mm).
        x_mm,
        /// World y (mm).
        y_mm,
        /// Rise above the release height (mm).
        height_mm,
        /// Vertical speed (mm/s).
        vz_mm_s,
        /// Roll (°).
        roll_deg,
        /// Pitch (°).
        pitch_deg,
        /// Yaw (°, wrapped to ±180°).
        yaw_deg,
        /// Tilt of the body axis from the vertical (°).
        tilt_deg,
        /// Body-frame angular velocity about x (°/s).
        wx_deg_s,
        /// About y (°/s).
        wy_deg_s,
        /// About z (°/s).
        wz_deg_s,
        /// Both wings' force along the stroke axes, period mean (mN).
        lift_mn,
        /// The dampers' sideways force, body x (mN).
        damper_fx_mn,
        /// Body y (mN).
        damper_fy_mn,
        /// Magnitude of the cage poles' force through the left wing (mN; 0 in open air).
        pole_left_mn,
        /// Through the right wing (mN).
        pole_right_mn,
        /// Magnitude of the body's own contact force, poles and floor (mN; 0 in open air).
        body_contact_mn,
    }
    /// `/trackway/body`, per period, trackway runs only.
    BodyMsg = "trackway_body" {
        /// Height above the floor (mm).
        height_mm,
        /// Both wings' lift, period mean (mN).
        lift_mn,
    }
}

impl StateMsg {
    fn of(r: &TraceRow) -> StateMsg {
        StateMsg {
            phi_deg: to_deg(r.phi),
            phi_dot_deg_s: to_deg(r.phi_dot),
            phi_rad: r.phi,
            phi_dot_rad_s: r.phi_dot,
        }
    }
}

impl TerminalsMsg {
    fn of(r: &SampleRow) -> TerminalsMsg {
        TerminalsMsg {
            v1_v: r.v1,
            v2_v: r.v2,
            v_diff_v: r.v1 - r.v2,
            omega_true_rad_s: r.omega_true,
        }
    }
}

impl EstimateMsg {
    fn of(r: &TraceRow) -> EstimateMsg {
        EstimateMsg {
            omega_est_rad_s: r.omega_est,
            valid: f64::from(u8::from(r.valid)),
            omega_true_rad_s: r.phi_dot,
            error_rad_s: r.omega_est - r.phi_dot,
        }
    }
}

impl DsaMsg {
    fn of(r: &TraceRow) -> DsaMsg {
        DsaMsg {
            tau_d: r.tau_d,
            u: r.u,
        }
    }
}

impl DriveMsg {
    fn of(r: &TraceRow) -> DriveMsg {
        DriveMsg {
            duty: r.duty,
            bridge_mode: f64::from(r.bridge_mode),
            fault: f64::from(r.fault),
        }
    }
}

impl MotorMsg {
    fn of(r: &TraceRow, kt_n_mm: f64) -> MotorMsg {
        MotorMsg {
            current_a: r.current,
            current_end_a: r.current_end,
            torque_n_mm: kt_n_mm * r.current,
        }
    }
}

/// `(topic suffix, fields)` of every channel a run always has; each field is a JSON number.
pub const TOPICS: &[(&str, &[&str])] = &[
    (StateMsg::GROUP, StateMsg::FIELDS),
    (TerminalsMsg::GROUP, TerminalsMsg::FIELDS),
    (EstimateMsg::GROUP, EstimateMsg::FIELDS),
    (DsaMsg::GROUP, DsaMsg::FIELDS),
    (DriveMsg::GROUP, DriveMsg::FIELDS),
    (MotorMsg::GROUP, MotorMsg::FIELDS),
];

/// The MCAP header profile of every log the simulator writes (`docs/mcap.md`).
pub const PROFILE: &str = "dsa-wing";

/// The MCAP header library: the writer and its version.
pub const LIBRARY: &str = concat!("dsa-sim ", env!("CARGO_PKG_VERSION"));

/// A JSON Schema (draft 2020-12) of an object whose fields are all required, each a
/// number or `null` (what the writer emits for a non-finite value).
#[derive(Serialize)]
struct JsonSchema<'a> {
    #[serde(rename = "$schema")]
    dialect: &'static str,
    title: &'a str,
    #[serde(rename = "type")]
    kind: &'static str,
    properties: Properties<'a>,
    required: &'a [&'a str],
}

/// `{"<field>":{"type":["number","null"]},...}` in field order.
struct Properties<'a>(&'a [&'a str]);

/// The JSON type of every field: a number, or `null` for a non-finite value.
#[derive(Serialize)]
struct NumberType {
    #[serde(rename = "type")]
    kind: [&'static str; 2],
}

impl Serialize for Properties<'_> {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.collect_map(self.0.iter().map(|f| {
            (
                *f,
                NumberType {
                    kind: ["number", "null"],
                },
            )
        }))
    }
}

/// The JSON Schema `name` of a message whose `fields` are all required, each a number or
/// `null`.
pub(crate) fn schema(name: &str, fields: &[&str]) -> String {
    let mut out = Vec::with_capacity(128 + 32 * fields.len());
    to_json(
        &JsonSchema {
            dialect: "https://json-schema.org/draft/2020-12/schema",
            title: name,
            kind: "object",
            properties: Properties(fields),
            required: fields,
        },
        &mut out,
    );
    String::from_utf8(out).expect("JSON is UTF-8")
}

/// A JSON message of `fields` with `values` (paired in order), as [`to_json`] writes it.
pub(crate) fn message(fields: &[&str], values: &[f64]) -> String {
    struct Fields<'a>(&'a [&'a str], &'a [f64]);
    impl Serialize for Fields<'_> {
        fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
            s.collect_map(self.0.iter().zip(self.1))
        }
    }
    let mut out = Vec::with_capacity(24 * fields.len());
    to_json(&Fields(fields, values), &mut out);
    String::from_utf8(out).expect("JSON is UTF-8")
}

pub(crate) fn ns(t: f64) -> u64 {
    (t * 1e9).round().max(0.0) as u64
}

/// An MCAP writing error as a [`SimError`]: the I/O error under `McapError::Io` (a full
/// disk, a file size limit) as [`SimError::Io`] with an empty path, which
/// [`write_atomic_with`] fills with the target's, so the message reads
/// `out/x.mcap: No space left on device (os error 28)`; anything else as
/// [`SimError::Mcap`].
pub(crate) fn mcap_err(e: mcap::McapError) -> SimError {
    match e {
        mcap::McapError::Io(source) => SimError::Io {
            path: String::new(),
            source,
        },
        other => SimError::Mcap(other.to_string()),
    }
}

/// Fields of the contact topic `/<wing>/contact` (runs with an obstacle only).
pub const CONTACT_FIELDS: &[&str] = ContactMsg::FIELDS;
/// Fields of the two-wing topic `/coupling/strings`.
pub const STRINGS_FIELDS: &[&str] = StringsMsg::FIELDS;

/// Counts of messages per topic that [`write_mcap`] writes for a run.
#[must_use]
pub fn expected_counts(run: &Run) -> BTreeMap<String, usize> {
    wing_counts(run, WING)
}

fn wing_counts(run: &Run, wing: &str) -> BTreeMap<String, usize> {
    let per_period = run.trace.t.len();
    let mut m: BTreeMap<String, usize> = TOPICS
        .iter()
        .map(|(t, _)| {
            let n = if *t == "terminals" {
                run.samples.t.len()
            } else {
                per_period
            };
            (format!("/{wing}/{t}"), n)
        })
        .collect();
    if !run.load.force_n.is_empty() {
        m.insert(format!("/{wing}/contact"), run.load.force_n.len());
    }
    m
}

/// Counts of messages per topic that [`write_pair_mcap`] writes.
#[must_use]
pub fn expected_pair_counts(run: &PairRun) -> BTreeMap<String, usize> {
    let mut m = wing_counts(&run.left, "left");
    m.extend(wing_counts(&run.right, "right"));
    if run.summary.coupled {
        m.insert("/coupling/strings".to_string(), run.stretch_m.len());
    }
    m
}

/// Writes a run's traces as MCAP to `path` (via `<path>.partial` and a rename).
pub fn write_mcap(run: &Run, path: &Path) -> Result<(), SimError> {
    write_atomic_with(path, Partial::Appended, |tmp| {
        let mut w = open(tmp)?;
        let summary =
            serde_json::to_string(&run.summary).map_err(|e| SimError::Mcap(e.to_string()))?;
        write_meta(&mut w, &run.scenario, summary)?;
        write_wing(&mut w, run, WING)?;
        w.finish().map_err(mcap_err)?;
        Ok(())
    })
}

/// Writes a two-wing run as MCAP: every single-wing topic under `/left/...` and
/// `/right/...`, and `/coupling/strings` when the strings are attached; the metadata
/// holds the base scenario and the pair summary.
pub fn write_pair_mcap(run: &PairRun, path: &Path) -> Result<(), SimError> {
    write_atomic_with(path, Partial::Appended, |tmp| {
        let mut w = open(tmp)?;
        write_two_wings(&mut w, &run.scenario, &run.summary, [&run.left, &run.right])?;
        if run.summary.coupled {
            let cid = json_channel(
                &mut w,
                &format!("dsa_wing.{}", StringsMsg::GROUP),
                "/coupling/strings",
                StringsMsg::FIELDS,
                &[],
            )?;
            let mut out = Writer::default();
            for (k, (s, tq)) in run.stretch_m.iter().zip(&run.string_torque_n_m).enumerate() {
                let t = run.left.trace.t.get(k).copied().unwrap_or(0.0);
                let msg = StringsMsg {
                    stretch1_mm: s[0] * 1e3,
                    stretch2_mm: s[1] * 1e3,
                    torque_left_n_mm: tq[0] * 1e3,
                    torque_right_n_mm: tq[1] * 1e3,
                };
                out.put(&mut w, cid, k as u32, t, &msg)?;
            }
        }
        w.finish().map_err(mcap_err)?;
        Ok(())
    })
}

/// Fields of the trackway topics `/<wing>/aero` and `/trackway/body`.
pub const AERO_FIELDS: &[&str] = AeroMsg::FIELDS;
/// Fields of `/trackway/body`.
pub const BODY_FIELDS: &[&str] = BodyMsg::FIELDS;

/// Writes a trackway run: both wings' topics (as [`write_pair_mcap`]), `/left/aero`,
/// `/right/aero` (lift, pitch) and `/trackway/body` (height, total lift).
pub fn write_trackway_mcap(run: &TrackwayRun, path: &Path) -> Result<(), SimError> {
    write_atomic_with(path, Partial::Appended, |tmp| {
        let mut w = open(tmp)?;
        write_two_wings(&mut w, &run.scenario, &run.summary, [&run.left, &run.right])?;
        let aero = aero_channels(&mut w)?;
        let bid = json_channel(
            &mut w,
            &format!("dsa_wing.{}", BodyMsg::GROUP),
            "/trackway/body",
            BodyMsg::FIELDS,
            &[],
        )?;
        let mut out = Writer::default();
        for (k, t) in run.t_s.iter().enumerate() {
            let (lift, pitch) = (run.lift_n[k], run.pitch_rad[k]);
            let seq = k as u32;
            out.put_aero(&mut w, aero, seq, *t, lift, pitch)?;
            let msg = BodyMsg {
                height_mm: run.height_m[k] * 1e3,
                lift_mn: (lift[0] + lift[1]) * 1e3,
            };
            out.put(&mut w, bid, seq, *t, &msg)?;
        }
        w.finish().map_err(mcap_err)?;
        Ok(())
    })
}

/// Fields of `/flight/body`.
pub const FLIGHT_BODY_FIELDS: &[&str] = FlightBodyMsg::FIELDS;

/// Foxglove's `foxglove.FrameTransform` (JSON encoding): the body pose on `/tf`, the
/// `world` → `body` transform, so the 3D panel shows the robot's axes moving.
const FRAME_TRANSFORM_SCHEMA: &str = r#"{"title":"foxglove.FrameTransform","type":"object","properties":{"timestamp":{"type":"object","properties":{"sec":{"type":"integer","minimum":0},"nsec":{"type":"integer","minimum":0,"maximum":999999999}}},"parent_frame_id":{"type":"string"},"child_frame_id":{"type":"string"},"translation":{"type":"object","properties":{"x":{"type":"number"},"y":{"type":"number"},"z":{"type":"number"}}},"rotation":{"type":"object","properties":{"x":{"type":"number"},"y":{"type":"number"},"z":{"type":"number"},"w":{"type":"number"}}}}}"#;

#[derive(Serialize)]
struct Stamp {
    sec: u64,
    nsec: u64,
}

#[derive(Serialize)]
struct Xyz {
    x: f64,
    y: f64,
    z: f64,
}

#[derive(Serialize)]
struct Xyzw {
    x: f64,
    y: f64,
    z: f64,
    w: f64,
}

#[derive(Serialize)]
struct FrameTransform {
    timestamp: Stamp,
    parent_frame_id: &'static str,
    child_frame_id: &'static str,
    translation: Xyz,
    rotation: Xyzw,
}

/// Writes a flight: both wings' topics (as [`write_pair_mcap`]), `/left/aero`,
/// `/right/aero` (lift, pitch), `/flight/body` (position, attitude, rates, lift, damper
/// force) and `/tf` (`foxglove.FrameTransform`, `world` → `body`, in m).
pub fn write_flight_mcap(run: &FlightRun, path: &Path) -> Result<(), SimError> {
    write_atomic_with(path, Partial::Appended, |tmp| {
        let mut w = open(tmp)?;
        write_two_wings(&mut w, &run.scenario, &run.summary, [&run.left, &run.right])?;
        let aero = aero_channels(&mut w)?;
        let bid = json_channel(
            &mut w,
            &format!("dsa_wing.{}", FlightBodyMsg::GROUP),
            "/flight/body",
            FlightBodyMsg::FIELDS,
            &[],
        )?;
        let sid = w
            .add_schema(
                "foxglove.FrameTransform",
                "jsonschema",
                FRAME_TRANSFORM_SCHEMA.as_bytes(),
            )
            .map_err(mcap_err)?;
        let tid = w
            .add_channel(sid, "/tf", "json", &BTreeMap::new())
            .map_err(mcap_err)?;
        let z0 = run.pose.first().map_or(0.0, |p| p.translation.vector.z);
        let mut out = Writer::default();
        for (k, t) in run.t_s.iter().enumerate() {
            let (lift, pitch) = (run.lift_n[k], run.pitch_rad[k]);
            let seq = k as u32;
            out.put_aero(&mut w, aero, seq, *t, lift, pitch)?;
            let p = run.pose[k];
            let (roll, pitch_b, yaw) = p.rotation.euler_angles();
            let tilt = (p.rotation * nalgebra::Vector3::z())
                .z
                .clamp(-1.0, 1.0)
                .acos();
            let (v, om, fd) = (run.velocity[k], run.omega[k], run.damper_force_n[k]);
            let pos = p.translation.vector;
            let msg = FlightBodyMsg {
                x_mm: pos.x * 1e3,
                y_mm: pos.y * 1e3,
                height_mm: (pos.z - z0) * 1e3,
                vz_mm_s: v.z * 1e3,
                roll_deg: to_deg(roll),
                pitch_deg: to_deg(pitch_b),
                yaw_deg: to_deg(yaw),
                tilt_deg: to_deg(tilt),
                wx_deg_s: to_deg(om.x),
                wy_deg_s: to_deg(om.y),
                wz_deg_s: to_deg(om.z),
                lift_mn: (lift[0] + lift[1]) * 1e3,
                damper_fx_mn: fd.x * 1e3,
                damper_fy_mn: fd.y * 1e3,
                pole_left_mn: run.pole_force_n[k][0].norm() * 1e3,
                pole_right_mn: run.pole_force_n[k][1].norm() * 1e3,
                body_contact_mn: run.body_contact_n[k].norm() * 1e3,
            };
            out.put(&mut w, bid, seq, *t, &msg)?;
            let q = p.rotation.quaternion();
            let tns = ns(*t);
            let tf = FrameTransform {
                timestamp: Stamp {
                    sec: tns / 1_000_000_000,
                    nsec: tns % 1_000_000_000,
                },
                parent_frame_id: "world",
                child_frame_id: "body",
                translation: Xyz {
                    x: pos.x,
                    y: pos.y,
                    z: pos.z,
                },
                rotation: Xyzw {
                    x: q.i,
                    y: q.j,
                    z: q.k,
                    w: q.w,
                },
            };
            out.put(&mut w, tid, seq, *t, &tf)?;
        }
        w.finish().map_err(mcap_err)?;
        Ok(())
    })
}

/// Adds a JSON channel on `topic` whose JSON Schema `schema_name` lists `fields` (every
/// one a number or `null`, all required), with channel metadata `meta`; returns the
/// channel id.
pub(crate) fn json_channel(
    w: &mut McapWriter,
    schema_name: &str,
    topic: &str,
    fields: &[&str],
    meta: &[(&str, &str)],
) -> Result<u16, SimError> {
    let sid = w
        .add_schema(
            schema_name,
            "jsonschema",
            schema(schema_name, fields).as_bytes(),
        )
        .map_err(mcap_err)?;
    let meta: BTreeMap<String, String> = meta
        .iter()
        .map(|(k, v)| ((*k).to_string(), (*v).to_string()))
        .collect();
    w.add_channel(sid, topic, "json", &meta).map_err(mcap_err)
}

pub(crate) type McapWriter = mcap::Writer<BufWriter<File>>;

pub(crate) fn open(path: &Path) -> Result<McapWriter, SimError> {
    let io = |e: std::io::Error| SimError::Io {
        path: path.display().to_string(),
        source: e,
    };
    let file = File::create(path).map_err(io)?;
    let opts = WriteOptions::new()
        .compression(Some(Compression::Zstd))
        .chunk_size(Some(1 << 20))
        .profile(PROFILE)
        .library(LIBRARY);
    opts.create(BufWriter::new(file)).map_err(mcap_err)
}

/// The start of every two-wing log (pair, trackway, flight): the scenario and `summary` as
/// metadata, then each wing's single-wing topics under `/left/...` and `/right/...`.
fn write_two_wings<S: Serialize>(
    w: &mut McapWriter,
    sc: &crate::Scenario,
    summary: &S,
    [left, right]: [&Run; 2],
) -> Result<(), SimError> {
    let summary = serde_json::to_string(summary).map_err(|e| SimError::Mcap(e.to_string()))?;
    write_meta(w, sc, summary)?;
    write_wing(w, left, "left")?;
    write_wing(w, right, "right")
}

/// The `/left/aero` and `/right/aero` channels (lift, pitch) of a trackway or a flight.
fn aero_channels(w: &mut McapWriter) -> Result<[u16; 2], SimError> {
    let group = format!("dsa_wing.{}", AeroMsg::GROUP);
    Ok([
        json_channel(w, &group, "/left/aero", AeroMsg::FIELDS, &[])?,
        json_channel(w, &group, "/right/aero", AeroMsg::FIELDS, &[])?,
    ])
}

fn write_meta(w: &mut McapWriter, sc: &crate::Scenario, summary: String) -> Result<(), SimError> {
    let mut scenario = BTreeMap::new();
    for (k, v) in sc.values() {
        let text = match v {
            Value::Text(t) => t,
            other => other.to_string(),
        };
        scenario.insert(k.to_string(), text);
    }
    w.write_metadata(&Metadata {
        name: "scenario".into(),
        metadata: scenario,
    })
    .map_err(mcap_err)?;
    let mut sm = BTreeMap::new();
    sm.insert("summary_json".to_string(), summary);
    sm.insert("scenario_toml".to_string(), sc.to_toml());
    w.write_metadata(&Metadata {
        name: "run".into(),
        metadata: sm,
    })
    .map_err(mcap_err)
}

/// Writes messages through one reused buffer.
#[derive(Default)]
struct Writer {
    buf: Vec<u8>,
}

impl Writer {
    /// Writes `msg` on channel `cid` with `sequence`, stamped `t` (s).
    fn put<M: Serialize>(
        &mut self,
        w: &mut McapWriter,
        cid: u16,
        sequence: u32,
        t: f64,
        msg: &M,
    ) -> Result<(), SimError> {
        self.buf.clear();
        to_json(msg, &mut self.buf);
        w.write_to_known_channel(
            &MessageHeader {
                channel_id: cid,
                sequence,
                log_time: ns(t),
                publish_time: ns(t),
            },
            &self.buf,
        )
        .map_err(mcap_err)
    }

    /// Writes one sample of `/left/aero` and `/right/aero` (`lift` N, `pitch` rad per wing).
    fn put_aero(
        &mut self,
        w: &mut McapWriter,
        [left, right]: [u16; 2],
        sequence: u32,
        t: f64,
        lift: [f64; 2],
        pitch: [f64; 2],
    ) -> Result<(), SimError> {
        for (j, cid) in [left, right].into_iter().enumerate() {
            let msg = AeroMsg {
                lift_mn: lift[j] * 1e3,
                pitch_deg: to_deg(pitch[j]),
            };
            self.put(w, cid, sequence, t, &msg)?;
        }
        Ok(())
    }
}

fn write_wing(w: &mut McapWriter, run: &Run, wing: &str) -> Result<(), SimError> {
    let with_contact = !run.load.force_n.is_empty();
    let contact = [(ContactMsg::GROUP, ContactMsg::FIELDS)];
    let extra: &[(&str, &[&str])] = if with_contact { &contact } else { &[] };
    let mut channels = BTreeMap::new();
    for (topic, fields) in TOPICS.iter().chain(extra) {
        let cid = json_channel(
            w,
            &format!("dsa_wing.{topic}"),
            &format!("/{wing}/{topic}"),
            fields,
            &[("wing", wing)],
        )?;
        channels.insert(*topic, cid);
    }
    let cid = |group: &str| channels[group];
    let (c_state, c_terminals, c_estimate) = (
        cid(StateMsg::GROUP),
        cid(TerminalsMsg::GROUP),
        cid(EstimateMsg::GROUP),
    );
    let (c_dsa, c_drive, c_motor) = (
        cid(DsaMsg::GROUP),
        cid(DriveMsg::GROUP),
        cid(MotorMsg::GROUP),
    );
    let c_contact = channels.get(ContactMsg::GROUP).copied();

    let kt_n_mm = run.scenario.params().motor.kt_n_mm_per_a;
    let tr = &run.trace;
    let sa = &run.samples;
    let mut out = Writer::default();
    let mut seq = 0u32;
    let mut next = || {
        seq = seq.wrapping_add(1);
        seq
    };
    // Interleave in time order: samples of period k precede its tick at t[k].
    let mut j = 0;
    for k in 0..tr.len() {
        let r = tr.row(k).expect("k < len");
        while j < sa.t.len() && sa.t[j] <= r.t {
            let s = sa.row(j).expect("j < len");
            out.put(w, c_terminals, next(), s.t, &TerminalsMsg::of(&s))?;
            j += 1;
        }
        let t = r.t;
        out.put(w, c_state, next(), t, &StateMsg::of(&r))?;
        out.put(w, c_estimate, next(), t, &EstimateMsg::of(&r))?;
        out.put(w, c_dsa, next(), t, &DsaMsg::of(&r))?;
        out.put(w, c_drive, next(), t, &DriveMsg::of(&r))?;
        out.put(w, c_motor, next(), t, &MotorMsg::of(&r, kt_n_mm))?;
        if let Some(c) = c_contact {
            let l = &run.load;
            let msg = ContactMsg {
                force_n: l.force_n[k],
                force_raw_n: l.force_raw_n[k],
                torque_n_mm: l.torque_n_m[k] * 1e3,
            };
            out.put(w, c, next(), t, &msg)?;
        }
    }
    while let Some(s) = sa.row(j) {
        out.put(w, c_terminals, next(), s.t, &TerminalsMsg::of(&s))?;
        j += 1;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The hand-written writer the messages used to come from (`format!("{x}")`, `null`
    /// for non-finite): the reference the serde output must equal byte for byte.
    fn by_hand(fields: &[&str], values: &[f64]) -> String {
        let body: Vec<String> = fields
            .iter()
            .zip(values)
            .map(|(f, v)| {
                let n = if v.is_finite() {
                    format!("{v}")
                } else {
                    "null".to_string()
                };
                format!("\"{f}\":{n}")
            })
            .collect();
        format!("{{{}}}", body.join(","))
    }

    const AWKWARD: [f64; 14] = [
        1.0,
        1e-7,
        -0.0,
        0.0,
        f64::NAN,
        f64::INFINITY,
        f64::NEG_INFINITY,
        1e300,
        5e-324,
        0.1 + 0.2,
        -123_456.789,
        f64::MAX,
        2.5e15,
        1.0 / 3.0,
    ];

    #[test]
    fn messages_keep_the_hand_written_number_format() {
        let names: Vec<String> = (0..AWKWARD.len()).map(|i| format!("f{i}")).collect();
        let fields: Vec<&str> = names.iter().map(String::as_str).collect();
        assert_eq!(message(&fields, &AWKWARD), by_hand(&fields, &AWKWARD));
        assert_eq!(message(&["a"], &[1.0]), "{\"a\":1}");
        assert_eq!(message(&["a"], &[1e-7]), "{\"a\":0.0000001}");
        assert_eq!(
            message(&["a", "b"], &[f64::NAN, -0.0]),
            "{\"a\":null,\"b\":-0}"
        );
        // A derived message struct writes the same bytes as the field list.
        let m = DriveMsg {
            duty: -0.7,
            bridge_mode: 2.0,
            fault: 0.0,
        };
        let mut out = Vec::new();
        to_json(&m, &mut out);
        assert_eq!(
            String::from_utf8(out).unwrap(),
            by_hand(DriveMsg::FIELDS, &[-0.7, 2.0, 0.0])
        );
    }

    #[test]
    fn schema_is_the_hand_written_one() {
        let fields = StateMsg::FIELDS;
        let props: Vec<String> = fields
            .iter()
            .map(|f| format!("\"{f}\":{{\"type\":[\"number\",\"null\"]}}"))
            .collect();
        let required: Vec<String> = fields.iter().map(|f| format!("\"{f}\"")).collect();
        let want = format!(
            "{{\"$schema\":\"https://json-schema.org/draft/2020-12/schema\",\"title\":\"dsa_wing.state\",\"type\":\"object\",\"properties\":{{{}}},\"required\":[{}]}}",
            props.join(","),
            required.join(",")
        );
        assert_eq!(schema("dsa_wing.state", fields), want);
    }

    #[test]
    fn topics_are_the_documented_ones() {
        let names: Vec<_> = TOPICS.iter().map(|(t, _)| *t).collect();
        assert_eq!(
            names,
            ["state", "terminals", "estimate", "dsa", "drive", "motor"]
        );
        assert_eq!(
            EstimateMsg::FIELDS,
            [
                "omega_est_rad_s",
                "valid",
                "omega_true_rad_s",
                "error_rad_s"
            ]
        );
        assert_eq!(CONTACT_FIELDS, ["force_n", "force_raw_n", "torque_n_mm"]);
    }
}
