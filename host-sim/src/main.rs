//! `dsa-sim`: run, sweep, analyse and calibrate the self-excited flapping wing.
//!
//! ```text
//! dsa-sim run [SCENARIO.toml] [--set key=value]... [--fidelity switching|averaged]
//!             [--duration-s T] [--seed N] [--out run.mcap] [--json]
//! dsa-sim sweep [SCENARIO.toml] --mu START:STOP:N --r3 START:STOP:N [--fidelity averaged]
//!             [--out grid.csv]
//! dsa-sim stability [SCENARIO.toml] [--set key=value]... [--json]
//! dsa-sim calibrate [SCENARIO.toml] [--log rig.csv|rig.mcap] [--points N] [--out table.toml] [--json]
//! dsa-sim collisions [SCENARIO.toml] --angles-deg 67.5,45,22.5,0,-22.5 [--out fig4.csv]
//! dsa-sim pair [SCENARIO.toml] [--set key=value]... [--out pair.mcap] [--json]
//! dsa-sim inertia-ratio [SCENARIO.toml] --ratios 0.88,1,1.23 [--out fig5gh.csv]
//! dsa-sim damage [SCENARIO.toml] --cuts 0,0.25,0.5 [--out fig6.csv]
//! dsa-sim trials [SCENARIO.toml] --mode async|sync --n N [--seed S] [--json]
//!             [--mcap-dir DIR] [--threads T]
//! dsa-sim pole-strike [SCENARIO.toml] --azimuth-deg 20 --distances-mm 15,45,70,75
//!             [--t-on-s 0.5] [--json]
//! dsa-sim keys [--json]
//! dsa-sim completions bash|zsh|fish|elvish|powershell
//! ```
//!
//! The CSV studies (`sweep`, `collisions`, `inertia-ratio`, `damage`) write the CSV to
//! `--out FILE` and nothing on standard output, or, with `--out -` or no `--out`, the CSV
//! alone on standard output; their one-line summaries go to standard error.
//!
//! Errors (unknown key, value out of range, unreadable file) print one line naming the
//! key, the value and the allowed range, exit with status 2, and leave no output file.
//! `--out` replaces only a regular file, never an input of the command
//! (`dsa_sim::io::atomic::check_target`, checked before the work starts).
//!
//! Standard output closed by its reader (`dsa-sim run --json | head -c 100`): the
//! command stops writing and exits quietly with status 0 — whatever it writes with
//! `--out` is complete by then, as files are written before anything is printed. Any other
//! error writing standard output (`> /dev/full`) is an error (status 2, `error: stdout:
//! ...`). Nothing is printed on standard error for a closed pipe; writes to a closed
//! standard error are ignored.
//!
//! One function per subcommand (`cmd_*`), over shared helpers: `write_atomic` (every
//! output file, `dsa_sim::io::atomic`), `outln!`/`out!` (standard output, its errors
//! returned), `print_json` and `bar`.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Duration;

use clap::{Args, CommandFactory, Parser, Subcommand};
use indicatif::{ProgressBar, ProgressStyle};
use serde::Serialize;

use dsa_sim::cli::ScenarioArgs;
use dsa_sim::config::keys::DefaultValue;
use dsa_sim::config::params::{Params, KEYS};
use dsa_sim::io::atomic::{check_target, write_atomic, Partial};
use dsa_sim::sim::{simulate_with, RunOptions, Summary};
use dsa_sim::studies::calibrate::{calibrate, CalibrationOptions};
use dsa_sim::studies::pair::PairSummary;
use dsa_sim::studies::stability::StabilityReport;
use dsa_sim::studies::sweep::{sweep, Range, SweepSpec};
use dsa_sim::{stability, write_mcap, SimError};

#[derive(Parser)]
#[command(
    name = "dsa-sim",
    version,
    about = "Closed-loop simulator of the self-excited (dSA) flapping wing"
)]
struct Cli {
    #[command(subcommand)]
    cmd: Cmd,
}

#[derive(Subcommand)]
enum Cmd {
    /// Run one scenario; print a summary (or JSON) and optionally write an MCAP log.
    Run(RunArgs),
    /// Run a (μ, r3) grid in parallel and write a CSV with the linear threshold.
    Sweep(SweepArgs),
    /// Eigenvalues of the linearised loop and the Hopf thresholds in μ and r3.
    Stability(StabilityArgs),
    /// Fit a monotone back-EMF → speed table from a simulated calibration run, or from a
    /// recorded calibration log (`--log`: terminal readings and a reference speed).
    Calibrate(CalibrateArgs),
    /// Paper Fig. 4: obstacle-angle sweep, dSA and synchronous drive, to a CSV.
    Collisions(CollisionsArgs),
    /// Paper Fig. 5: two wings, each with its own controller, coupled by crossed strings.
    Pair(PairArgs),
    /// Paper Fig. 5G,H: inertia-ratio sweep I1/I2 of the pair, coupled and uncoupled, to a CSV.
    InertiaRatio(InertiaRatioArgs),
    /// Paper Fig. 6C,D: wing cuts, dSA vs a synchronous drive kept at the intact dSA
    /// frequency and stroke, to a CSV.
    Damage(DamageArgs),
    /// Issue 11: one wing striking a cage pole every stroke, rigid vs compliant wing, dSA
    /// vs sync at the free dSA frequency: the lift kept (Markdown table or JSON).
    PoleStrike(PoleStrikeArgs),
    /// Paper Fig. 6B,E: the robot on the vertical trackway, lifted by both wings
    /// (`wing.model = "blade_element"`): height over time, climb time, steady height.
    Trackway(TrackwayArgs),
    /// Paper Fig. 7A–D, Fig. 1F: one free flight of the 6-DoF robot in open air (its
    /// dampers, both wings with their own controllers and the strings): outcome, climb,
    /// attitude.
    Fly(FlyArgs),
    /// Paper Fig. 7F–H: N flights from randomised releases (paired between the drives by
    /// the seed), in parallel: success rate with its Wilson 95 % interval, failures by
    /// cause.
    Trials(TrialsArgs),
    /// Convert a capture of the firmware's telemetry UART (raw bytes, docs/telemetry.md)
    /// into an MCAP log with the simulator's topics (`/left/...`, `/right/...`).
    TelemetryToMcap(TelemetryToMcapArgs),
    /// Identify the wing and motor parameters (I, k, b, Γ, τc, R, L) from a log of the
    /// robot flapping under a broadband drive; write them as a scenario file.
    Identify(IdentifyArgs),
    /// Tune μ and r3 (κ held) for a target steady frequency and half amplitude within the
    /// duty limit; margins to the Hopf threshold and to duty saturation.
    Tune(TuneArgs),
    /// Recover the `.partial` MCAP of a killed run into a complete MCAP file (the whole
    /// chunks before the cut; docs/mcap.md).
    Recover(RecoverArgs),
    /// List every scenario key with its default and allowed values.
    Keys(KeysArgs),
    /// Print a shell completion script (bash, zsh, fish, elvish, powershell) on stdout.
    Completions(CompletionsArgs),
}

// The options of each subcommand. Plain `//` comments here: a doc comment on these
// structs would become the subcommand's help text in place of the variant's above.

// `dsa-sim run`.
#[derive(Args)]
struct RunArgs {
    #[command(flatten)]
    s: ScenarioArgs,
    /// Write the run as MCAP (Foxglove) to this path.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Print one JSON object instead of the human summary.
    #[arg(long)]
    json: bool,
    /// No progress bar.
    #[arg(long)]
    quiet: bool,
}

// `dsa-sim sweep`.
#[derive(Args)]
struct SweepArgs {
    #[command(flatten)]
    s: ScenarioArgs,
    /// μ range START:STOP:N.
    #[arg(long)]
    mu: String,
    /// r3 range START:STOP:N (1/s).
    #[arg(long)]
    r3: String,
    /// CSV output path; `-` or none: standard output.
    #[arg(long)]
    out: Option<PathBuf>,
    /// No progress bar.
    #[arg(long)]
    quiet: bool,
}

// `dsa-sim stability`.
#[derive(Args)]
struct StabilityArgs {
    #[command(flatten)]
    s: ScenarioArgs,
    /// Print JSON.
    #[arg(long)]
    json: bool,
}

// `dsa-sim calibrate`.
#[derive(Args)]
struct CalibrateArgs {
    #[command(flatten)]
    s: ScenarioArgs,
    /// Table points (2–16).
    #[arg(long, default_value_t = 9)]
    points: usize,
    /// Fit a recorded calibration log instead of a simulated run: a CSV (`v_diff_v` or
    /// `v1_v`,`v2_v`; `omega_ref_rad_s`; optional `t_s`) or an MCAP
    /// (`/<wing>/terminals` `v_diff_v`, `/<wing>/reference` `omega_rad_s`); docs/identify.md.
    #[arg(long)]
    log: Option<PathBuf>,
    /// Topic prefix of an MCAP calibration log (wing0, left, right); default: the first
    /// with both topics.
    #[arg(long)]
    wing: Option<String>,
    /// Speed (rad/s) the reference must reach in both directions, else the log is refused.
    #[arg(long = "min-speed-rad-s", default_value_t = dsa_sim::studies::calibrate::DEFAULT_MIN_SPEED_RAD_S)]
    min_speed_rad_s: f64,
    /// Write the `[calibration]` TOML snippet here.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Print JSON.
    #[arg(long)]
    json: bool,
}

// `dsa-sim collisions`.
#[derive(Args)]
struct CollisionsArgs {
    #[command(flatten)]
    s: ScenarioArgs,
    /// Obstacle angles φ* (°), comma separated.
    #[arg(long = "angles-deg", value_delimiter = ',', allow_hyphen_values = true)]
    angles_deg: Vec<f64>,
    /// CSV output path; `-` or none: standard output.
    #[arg(long)]
    out: Option<PathBuf>,
}

// `dsa-sim pole-strike`.
#[derive(Args)]
struct PoleStrikeArgs {
    #[command(flatten)]
    s: ScenarioArgs,
    /// Pole azimuth from the wing's φ = 0 direction (°).
    #[arg(
        long = "azimuth-deg",
        allow_hyphen_values = true,
        default_value_t = 20.0
    )]
    azimuth_deg: f64,
    /// Pole distances from the stroke axis (mm), comma separated.
    #[arg(
        long = "distances-mm",
        value_delimiter = ',',
        default_value = "15,45,70,75"
    )]
    distances_mm: Vec<f64>,
    /// When the pole is put in place (s), before the analysis window.
    #[arg(long = "t-on-s", default_value_t = 0.5)]
    t_on_s: f64,
    /// Print JSON instead of the Markdown table.
    #[arg(long)]
    json: bool,
}

// `dsa-sim pair`.
#[derive(Args)]
struct PairArgs {
    #[command(flatten)]
    s: ScenarioArgs,
    /// Write both wings as MCAP (`/left/...`, `/right/...`, `/coupling/strings`).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Print one JSON object instead of the human summary.
    #[arg(long)]
    json: bool,
}

// `dsa-sim trackway`.
#[derive(Args)]
struct TrackwayArgs {
    #[command(flatten)]
    s: ScenarioArgs,
    /// Write both wings and the body as MCAP (`/left/...`, `/right/...`, `/trackway/body`).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Print one JSON object instead of the human summary.
    #[arg(long)]
    json: bool,
}

// `dsa-sim fly`.
#[derive(Args)]
struct FlyArgs {
    #[command(flatten)]
    s: ScenarioArgs,
    /// Write the flight as MCAP (`/tf` body pose, `/flight/body`, `/left/...`, `/right/...`).
    #[arg(long)]
    mcap: Option<PathBuf>,
    /// Release position x (mm, world frame, from the cage axis).
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    x_mm: f64,
    /// Release position y (mm).
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    y_mm: f64,
    /// Release yaw (°).
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    yaw_deg: f64,
    /// Release roll (°).
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    roll_deg: f64,
    /// Release pitch (°).
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    pitch_deg: f64,
    /// Print one JSON object instead of the human summary.
    #[arg(long)]
    json: bool,
}

// `dsa-sim trials`.
#[derive(Args)]
struct TrialsArgs {
    #[command(flatten)]
    s: ScenarioArgs,
    /// Drive of every trial: async (dSA) or sync (same as `--set sim.mode=...`).
    #[arg(long)]
    mode: String,
    /// Number of trials (indices 0 .. N).
    #[arg(long)]
    n: u64,
    /// Print one JSON object (every trial) instead of the human summary.
    #[arg(long)]
    json: bool,
    /// Write each trial's flight as MCAP into this directory (`trial_0000.mcap`, ...).
    #[arg(long)]
    mcap_dir: Option<PathBuf>,
    /// Worker threads (default: one per core).
    #[arg(long)]
    threads: Option<usize>,
    /// No progress bar.
    #[arg(long)]
    quiet: bool,
}

// `dsa-sim inertia-ratio`.
#[derive(Args)]
struct InertiaRatioArgs {
    #[command(flatten)]
    s: ScenarioArgs,
    /// Inertia ratios I1/I2 (left wing's total over the right's), comma separated.
    #[arg(long, value_delimiter = ',')]
    ratios: Vec<f64>,
    /// CSV output path; `-` or none: standard output.
    #[arg(long)]
    out: Option<PathBuf>,
}

// `dsa-sim damage`.
#[derive(Args)]
struct DamageArgs {
    #[command(flatten)]
    s: ScenarioArgs,
    /// Cut fractions `wing.cut_fraction`, comma separated.
    #[arg(long, value_delimiter = ',')]
    cuts: Vec<f64>,
    /// CSV output path; `-` or none: standard output.
    #[arg(long)]
    out: Option<PathBuf>,
}

// `dsa-sim keys`.
#[derive(Args)]
struct KeysArgs {
    /// Print a JSON array, one object per key (`key`, `unit`, `kind`, `range`, `choices`,
    /// `default`, `si_scale`, `doc`, `accepted`).
    #[arg(long)]
    json: bool,
}

// `dsa-sim completions`.
#[derive(Args)]
struct CompletionsArgs {
    /// The shell.
    shell: clap_complete::Shell,
}

// `dsa-sim telemetry-to-mcap`.
#[derive(Args)]
struct TelemetryToMcapArgs {
    /// The capture: the raw byte stream as a serial adapter recorded it.
    capture: PathBuf,
    /// MCAP output path (written via `<out>.partial`, renamed when complete).
    #[arg(long)]
    out: PathBuf,
    /// The firmware's PWM frequency, Hz: the time base (`period_index / pwm_hz`).
    #[arg(long, default_value_t = 2000.0)]
    pwm_hz: f64,
    /// Print the capture summary as one JSON object.
    #[arg(long)]
    json: bool,
}

// `dsa-sim identify`.
#[derive(Args)]
struct IdentifyArgs {
    /// The log: a simulator MCAP or a `telemetry-to-mcap` file.
    log: PathBuf,
    /// Write the identified robot as a scenario file (`dsa-sim run FILE`).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Back-EMF constant (V·s/rad) from the calibration; default: the log's
    /// `calibration.ke_v_s_per_rad`.
    #[arg(long = "ke-v-s-per-rad")]
    ke_v_s_per_rad: Option<f64>,
    /// Winding resistance (Ω) if known (else estimated from a current topic).
    #[arg(long = "resistance-ohm")]
    resistance_ohm: Option<f64>,
    /// Ignore a current topic even if the log has one.
    #[arg(long)]
    no_current: bool,
    /// Supply (V) for a log without a board topic.
    #[arg(long = "supply-v")]
    supply_v: Option<f64>,
    /// Half width of the zero-phase filter kernel (ms).
    #[arg(long = "kernel-ms", default_value_t = 8.0)]
    kernel_ms: f64,
    /// Topic prefix (wing0, left, right); default: the first with data.
    #[arg(long)]
    wing: Option<String>,
    /// Print the report as one JSON object.
    #[arg(long)]
    json: bool,
}

// `dsa-sim tune`.
#[derive(Args)]
struct TuneArgs {
    #[command(flatten)]
    s: ScenarioArgs,
    /// Target steady frequency (Hz).
    #[arg(long = "frequency-hz")]
    frequency_hz: f64,
    /// Target half amplitude, zero to peak (°).
    #[arg(long = "amplitude-deg")]
    amplitude_deg: f64,
    /// Print the report as one JSON object (`dsa.mu`, `dsa.r3_per_s`, `dsa.kappa`, ...).
    #[arg(long)]
    json: bool,
}

// `dsa-sim recover`.
#[derive(Args)]
struct RecoverArgs {
    /// The truncated MCAP file (e.g. `run.mcap.partial`).
    input: PathBuf,
    /// Complete MCAP output path (written via `<out>.partial`, renamed when complete).
    #[arg(long)]
    out: PathBuf,
    /// Print what was recovered as one JSON object.
    #[arg(long)]
    json: bool,
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let res = match cli.cmd {
        Cmd::Run(a) => cmd_run(a),
        Cmd::Sweep(a) => cmd_sweep(a),
        Cmd::Stability(a) => cmd_stability(a),
        Cmd::Calibrate(a) => cmd_calibrate(a),
        Cmd::Collisions(a) => cmd_collisions(a),
        Cmd::PoleStrike(a) => cmd_pole_strike(a),
        Cmd::Pair(a) => cmd_pair(a),
        Cmd::InertiaRatio(a) => cmd_inertia_ratio(a),
        Cmd::Damage(a) => cmd_damage(a),
        Cmd::Trackway(a) => cmd_trackway(a),
        Cmd::Fly(a) => cmd_fly(a),
        Cmd::Trials(a) => cmd_trials(a),
        Cmd::TelemetryToMcap(a) => cmd_telemetry_to_mcap(a),
        Cmd::Identify(a) => cmd_identify(a),
        Cmd::Tune(a) => cmd_tune(a),
        Cmd::Recover(a) => cmd_recover(a),
        Cmd::Keys(a) => cmd_keys(&a),
        Cmd::Completions(a) => cmd_completions(&a),
    };
    // What the reports left in stdout's buffer (a last line without a newline).
    let res = res.and_then(|()| std::io::stdout().flush().map_err(Failure::Stdout));
    match res {
        Ok(()) => ExitCode::SUCCESS,
        // The reader closed the pipe: it has what it wanted (see the module doc).
        Err(Failure::Stdout(e)) if e.kind() == std::io::ErrorKind::BrokenPipe => ExitCode::SUCCESS,
        Err(e) => {
            let _ = writeln!(std::io::stderr(), "error: {e}");
            ExitCode::from(2)
        }
    }
}

/// Why a subcommand failed: the simulator's error, or writing standard output.
#[derive(Debug)]
enum Failure {
    /// Bad input, an unwritable output file, a failed computation.
    Sim(SimError),
    /// Writing standard output failed (a closed pipe ends the program quietly).
    Stdout(std::io::Error),
}

impl From<SimError> for Failure {
    fn from(e: SimError) -> Self {
        Failure::Sim(e)
    }
}

impl std::fmt::Display for Failure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Failure::Sim(e) => e.fmt(f),
            Failure::Stdout(e) => write!(f, "stdout: {e}"),
        }
    }
}

/// The result of a subcommand.
type CmdResult = Result<(), Failure>;

/// `println!` onto standard output that returns its error (as [`Failure::Stdout`]) from
/// the enclosing function instead of panicking.
macro_rules! outln {
    ($($arg:tt)*) => {
        writeln!(std::io::stdout(), $($arg)*).map_err(Failure::Stdout)?
    };
}

/// `print!` onto standard output, as [`outln!`].
macro_rules! out {
    ($($arg:tt)*) => {
        write!(std::io::stdout(), $($arg)*).map_err(Failure::Stdout)?
    };
}

/// Refuses the output path `out` (and its temporary path) if it exists as anything but a
/// regular file or is one of the command's input files; before the work starts.
fn check_out(out: Option<&Path>, partial: Partial, inputs: &[Option<&Path>]) -> CmdResult {
    if let Some(out) = out {
        let inputs: Vec<&Path> = inputs.iter().flatten().copied().collect();
        check_target(out, partial, &inputs)?;
    }
    Ok(())
}

// ---- shared helpers ----

/// The temporary name of the CSV files (`grid.csv` → `grid.csv.partial`).
const CSV_PARTIAL: Partial = Partial::Extension("csv.partial");

/// The temporary name of `calibrate --out` (`cal.toml` → `cal.partial`, the name it
/// always had).
const CAL_PARTIAL: Partial = Partial::Extension("partial");

/// The file a study's `--out` names: `None` for no `--out` or `--out -` (standard output).
fn csv_file(out: Option<&Path>) -> Option<&Path> {
    out.filter(|p| p.as_os_str() != "-")
}

/// Writes a study's CSV `text` to the file `out` (via `<out stem>.csv.partial` and a
/// rename), or to standard output without one ([`csv_file`]): the CSV alone, nothing else.
fn write_csv(out: Option<&Path>, text: &str) -> CmdResult {
    match out {
        Some(path) => Ok(write_atomic(path, CSV_PARTIAL, text.as_bytes())?),
        None => {
            out!("{text}");
            Ok(())
        }
    }
}

/// Where [`write_csv`] wrote, for a summary on stderr.
fn csv_dest(out: Option<&Path>) -> String {
    out.map_or_else(|| "stdout".to_string(), |p| p.display().to_string())
}

/// `writeln!` onto standard error (prose beside a CSV on stdout); its errors ignored.
macro_rules! note {
    ($($arg:tt)*) => {
        let _ = writeln!(std::io::stderr(), $($arg)*);
    };
}

/// Prints `value` as pretty JSON and a newline; a serialisation error becomes `err`'s
/// variant (each subcommand keeps the one it always reported).
fn print_json<T: Serialize>(value: &T, err: fn(String) -> SimError) -> CmdResult {
    let text = serde_json::to_string_pretty(value).map_err(|e| err(e.to_string()))?;
    outln!("{text}");
    Ok(())
}

/// A progress bar of `len` steps labelled `what` on stderr, ticking every 200 ms; hidden
/// when `quiet`.
fn bar(len: u64, quiet: bool, what: &str) -> ProgressBar {
    if quiet {
        return ProgressBar::hidden();
    }
    let b = ProgressBar::new(len);
    b.set_style(
        ProgressStyle::with_template(&format!(
            "{what} [{{bar:40}}] {{pos}}/{{len}} {{elapsed_precise}} eta {{eta}}"
        ))
        .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    b.enable_steady_tick(Duration::from_millis(200));
    b
}

/// `12.34 Hz`, or `—` without a frequency.
fn hz(f: Option<f64>) -> String {
    f.map_or_else(|| "—".to_string(), |f| format!("{f:.2} Hz"))
}

// ---- subcommands ----

fn cmd_run(a: RunArgs) -> CmdResult {
    check_out(
        a.out.as_deref(),
        Partial::Appended,
        &[a.s.scenario.as_deref()],
    )?;
    let sc = a.s.load()?;
    let pb = bar(1000, a.quiet || a.json, "simulating");
    let cb = |f: f64| pb.set_position((f * 1000.0) as u64);
    let runres = simulate_with(
        &sc,
        &RunOptions {
            record: a.out.is_some(),
            progress: Some(&cb),
        },
    );
    pb.finish_and_clear();
    let r = runres?;
    if let Some(path) = &a.out {
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir).map_err(|e| SimError::Io {
                path: dir.display().to_string(),
                source: e,
            })?;
        }
        write_mcap(&r, path)?;
    }
    if a.json {
        print_json(&r.summary, SimError::Request)
    } else {
        print_summary(&r.summary, r.scenario.params(), r.wall_time_s)?;
        if let Some(path) = &a.out {
            outln!("log           {}", path.display());
        }
        Ok(())
    }
}

fn cmd_sweep(a: SweepArgs) -> CmdResult {
    let out = csv_file(a.out.as_deref());
    check_out(out, CSV_PARTIAL, &[a.s.scenario.as_deref()])?;
    let base = a.s.load()?;
    let spec = SweepSpec {
        base,
        mu: Range::parse("--mu", &a.mu)?,
        r3: Range::parse("--r3", &a.r3)?,
    };
    let n = spec.mu.n.saturating_mul(spec.r3.n);
    let pb = bar(n as u64, a.quiet, "sweeping");
    let cb = |k: usize| pb.set_position(k as u64);
    let t0 = std::time::Instant::now();
    let pts = sweep(&spec, Some(&cb));
    pb.finish_and_clear();
    let pts = pts?;
    write_csv(out, &dsa_sim::studies::sweep::to_csv(&pts))?;
    let dt = t0.elapsed().as_secs_f64();
    note!(
        "{} points in {:.1} s ({:.1} points/s) → {}",
        pts.len(),
        dt,
        pts.len() as f64 / dt,
        csv_dest(out)
    );
    Ok(())
}

fn cmd_stability(a: StabilityArgs) -> CmdResult {
    let sc = a.s.load()?;
    let r = stability(&sc)?;
    if a.json {
        print_json(&r, SimError::Request)
    } else {
        print_stability(&r)
    }
}

fn cmd_calibrate(a: CalibrateArgs) -> CmdResult {
    check_out(
        a.out.as_deref(),
        CAL_PARTIAL,
        &[a.s.scenario.as_deref(), a.log.as_deref()],
    )?;
    let sc = a.s.load()?;
    let opts = CalibrationOptions {
        points: a.points,
        min_speed_rad_s: a.min_speed_rad_s,
    };
    let fit = match &a.log {
        Some(log) => {
            dsa_sim::studies::calibrate::calibrate_from_file(&sc, log, a.wing.as_deref(), &opts)?
        }
        None => calibrate(&sc, &opts)?,
    };
    if let Some(path) = &a.out {
        write_atomic(path, CAL_PARTIAL, fit.to_toml().as_bytes())?;
    }
    if a.json {
        print_json(&fit, SimError::Request)
    } else {
        outln!(
            "{} samples, RMS residual {:.3} rad/s, least-squares Ke {:.5} V·s/rad (solver {})",
            fit.samples,
            fit.rms_residual_rad_s,
            fit.linear_ke_v_s_per_rad,
            fit.status
        );
        out!("{}", fit.to_toml());
        Ok(())
    }
}

fn cmd_collisions(a: CollisionsArgs) -> CmdResult {
    let out = csv_file(a.out.as_deref());
    check_out(out, CSV_PARTIAL, &[a.s.scenario.as_deref()])?;
    let base = a.s.load()?;
    let sw = dsa_sim::studies::collision::collision_sweep(&base, &a.angles_deg)?;
    write_csv(out, &sw.to_csv())?;
    note!(
        "unobstructed dSA {:.2} Hz, {:.1}° (synchronous drive at that frequency)",
        sw.free_frequency_hz,
        sw.free_amplitude_deg
    );
    Ok(())
}

fn cmd_pole_strike(a: PoleStrikeArgs) -> CmdResult {
    let base = a.s.load()?;
    if !a.azimuth_deg.is_finite() || a.azimuth_deg.abs() > 180.0 {
        return Err(
            SimError::invalid("--azimuth-deg", a.azimuth_deg, "must be in [-180, 180]").into(),
        );
    }
    let d: Vec<f64> = a.distances_mm.iter().map(|x| x * 1e-3).collect();
    let t = dsa_sim::studies::pole_strike::pole_strike(
        &base,
        a.azimuth_deg.to_radians(),
        &d,
        a.t_on_s,
    )?;
    if a.json {
        return print_json(&t, SimError::Request);
    }
    out!("{}", t.to_markdown());
    note!(
        "free dSA {} / {:.1} mN, free sync {:.1} mN (at that frequency)",
        hz(t.free[0].frequency_hz),
        t.free[0].lift_mn,
        t.free[1].lift_mn
    );
    Ok(())
}

/// The shape `pair`, `trackway` and `fly` share: check that `mcap` may be written (before
/// anything runs), load the scenario, simulate it (recording the traces only when an MCAP
/// is asked for) and write the MCAP atomically.
fn simulate_and_log<R>(
    s: &ScenarioArgs,
    mcap: Option<&Path>,
    simulate: impl FnOnce(&dsa_sim::Scenario, &RunOptions) -> Result<R, SimError>,
    write: fn(&R, &Path) -> Result<(), SimError>,
) -> Result<R, Failure> {
    check_out(mcap, Partial::Appended, &[s.scenario.as_deref()])?;
    let sc = s.load()?;
    let r = simulate(
        &sc,
        &RunOptions {
            record: mcap.is_some(),
            progress: None,
        },
    )?;
    if let Some(path) = mcap {
        write(&r, path)?;
    }
    Ok(r)
}

fn cmd_pair(a: PairArgs) -> CmdResult {
    let r = simulate_and_log(
        &a.s,
        a.out.as_deref(),
        dsa_sim::studies::pair::simulate_pair,
        dsa_sim::io::mcap_out::write_pair_mcap,
    )?;
    if a.json {
        print_json(&r.summary, SimError::Request)
    } else {
        print_pair_summary(&r.summary)
    }
}

fn cmd_trackway(a: TrackwayArgs) -> CmdResult {
    let r = simulate_and_log(
        &a.s,
        a.out.as_deref(),
        dsa_sim::studies::trackway::simulate_trackway,
        dsa_sim::io::mcap_out::write_trackway_mcap,
    )?;
    if a.json {
        return print_json(&r.summary, SimError::Request);
    }
    let sm = &r.summary;
    let opt =
        |x: Option<f64>, unit: &str| x.map_or("never".to_string(), |v| format!("{v:.3} {unit}"));
    outln!(
        "left          {}, {:.1}°, lift {:.1} mN",
        hz(sm.left.frequency_hz),
        sm.left.amplitude_deg,
        sm.left_lift_mn
    );
    outln!(
        "right         {}, {:.1}°, lift {:.1} mN",
        hz(sm.right.frequency_hz),
        sm.right.amplitude_deg,
        sm.right_lift_mn
    );
    outln!(
        "lift          {:.1} mN against a weight of {:.1} mN ({})",
        sm.lift_mn,
        sm.weight_mn,
        sm.mount
    );
    outln!(
        "height        max {:.1} mm, steady {:.1} mm, lift-off {}, top reached {}",
        sm.max_height_mm,
        sm.steady_height_mm,
        opt(sm.liftoff_time_s, "s"),
        opt(sm.climb_time_s, "s")
    );
    if let Some(z) = sm.obstacle_min_height_mm {
        outln!(
            "obstacle      lowest {z:.1} mm, back at the top {} after removal",
            opt(sm.recovery_time_s, "s")
        );
    }
    Ok(())
}

fn cmd_fly(a: FlyArgs) -> CmdResult {
    let release = dsa_sim::studies::flight::Release {
        x_m: a.x_mm * 1e-3,
        y_m: a.y_mm * 1e-3,
        yaw_rad: a.yaw_deg.to_radians(),
        roll_rad: a.roll_deg.to_radians(),
        pitch_rad: a.pitch_deg.to_radians(),
    };
    let r = simulate_and_log(
        &a.s,
        a.mcap.as_deref(),
        |sc, opts| dsa_sim::studies::flight::simulate_flight(sc, &release, opts),
        dsa_sim::io::mcap_out::write_flight_mcap,
    )?;
    if a.json {
        return print_json(&r.summary, SimError::Request);
    }
    let sm = &r.summary;
    let opt =
        |x: Option<f64>, unit: &str| x.map_or("never".to_string(), |v| format!("{v:.3} {unit}"));
    outln!(
        "outcome       {:?} (failure at {}), top reached {}",
        sm.outcome,
        opt(sm.failure_time_s, "s"),
        opt(sm.top_time_s, "s")
    );
    outln!(
        "height        max {:.1} mm, final {:.1} mm, {:.1} mm after 1 s",
        sm.max_height_mm,
        sm.final_height_mm,
        sm.climb_mm_in_1s
    );
    outln!(
        "attitude      max tilt {:.1}°, mean yaw rate {:.1}°/s, max radius {:.1} mm",
        sm.max_tilt_deg,
        sm.mean_yaw_rate_deg_per_s,
        sm.max_radius_mm
    );
    outln!(
        "wings         left {}, {:.1}°, {:.1} mN; right {}, {:.1}°, {:.1} mN; weight {:.1} mN",
        hz(sm.left.frequency_hz),
        sm.left.amplitude_deg,
        sm.left_lift_mn,
        hz(sm.right.frequency_hz),
        sm.right.amplitude_deg,
        sm.right_lift_mn,
        sm.weight_mn
    );
    Ok(())
}

fn cmd_trials(a: TrialsArgs) -> CmdResult {
    use dsa_sim::studies::trials::{mcap_name, parse_mode, run_trials, TrialOptions};
    let mode = parse_mode("--mode", &a.mode)?;
    dsa_sim::io::limits::check_trials("--n", a.n)?;
    dsa_sim::io::limits::check_threads("--threads", a.threads)?;
    let sc = a.s.load()?;
    if let Some(dir) = &a.mcap_dir {
        let max = dsa_sim::io::limits::MAX_TRIAL_LOGS;
        if a.n > max {
            return Err(SimError::invalid(
                "--n",
                a.n,
                format!("must be at most {max} with --mcap-dir (one log of ≈ 11 MB per trial)"),
            )
            .into());
        }
        let io = |e: std::io::Error| SimError::Io {
            path: dir.display().to_string(),
            source: e,
        };
        std::fs::create_dir_all(dir).map_err(io)?;
        for i in 0..a.n {
            check_out(
                Some(&dir.join(mcap_name(i))),
                Partial::Appended,
                &[a.s.scenario.as_deref()],
            )?;
        }
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(a.threads.unwrap_or(0))
        .build()
        .map_err(|e| SimError::Request(e.to_string()))?;
    let write = |d: &dsa_sim::studies::trials::TrialDraw,
                 run: &dsa_sim::studies::flight::FlightRun| {
        match &a.mcap_dir {
            Some(dir) => {
                dsa_sim::io::mcap_out::write_flight_mcap(run, &dir.join(mcap_name(d.index)))
            }
            None => Ok(()),
        }
    };
    let pb = bar(a.n, a.quiet || a.json, "flying");
    let cb = |k: usize| pb.set_position(k as u64);
    let t0 = std::time::Instant::now();
    let rep = pool.install(|| {
        run_trials(
            &sc,
            mode,
            a.n,
            &TrialOptions {
                record: a.mcap_dir.is_some(),
                on_flight: Some(&write),
                progress: Some(&cb),
            },
        )
    });
    pb.finish_and_clear();
    let rep = rep?;
    let wall = t0.elapsed().as_secs_f64();
    if a.json {
        return print_json(&rep, SimError::Request);
    }
    let pct = |x: f64| 100.0 * x;
    outln!(
        "trials        {} × {} ({}, seed {})",
        rep.n,
        rep.mode,
        rep.scenario,
        rep.seed
    );
    outln!(
        "success       {}/{} = {:.1} %, Wilson 95 % [{:.1}, {:.1}] %",
        rep.successes,
        rep.n,
        pct(rep.success_rate),
        pct(rep.wilson95[0]),
        pct(rep.wilson95[1])
    );
    outln!(
        "failures      tip_over {}, sinking {}, escape {}",
        rep.failures.tip_over,
        rep.failures.sinking,
        rep.failures.escape
    );
    outln!(
        "wall time     {wall:.2} s ({:.3} s per flight)",
        wall / rep.n as f64
    );
    if let Some(dir) = &a.mcap_dir {
        outln!("logs          {}/trial_*.mcap", dir.display());
    }
    Ok(())
}

fn cmd_inertia_ratio(a: InertiaRatioArgs) -> CmdResult {
    let out = csv_file(a.out.as_deref());
    check_out(out, CSV_PARTIAL, &[a.s.scenario.as_deref()])?;
    let base = a.s.load()?;
    let pts = dsa_sim::studies::inertia_ratio::inertia_ratio_sweep(&base, &a.ratios)?;
    write_csv(out, &dsa_sim::studies::inertia_ratio::to_csv(&pts))
}

fn cmd_damage(a: DamageArgs) -> CmdResult {
    let out = csv_file(a.out.as_deref());
    check_out(out, CSV_PARTIAL, &[a.s.scenario.as_deref()])?;
    let base = a.s.load()?;
    let st = dsa_sim::studies::damage::wing_damage(&base, &a.cuts)?;
    write_csv(out, &st.to_csv())?;
    note!(
        "intact dSA {:.2} Hz, {:.1}°; synchronous drive {:.4} sin at {:.2} Hz gives {:.1}°",
        st.intact_frequency_hz,
        st.intact_amplitude_deg,
        st.sync_amplitude,
        st.intact_frequency_hz,
        st.sync_intact_amplitude_deg
    );
    Ok(())
}

fn cmd_telemetry_to_mcap(a: TelemetryToMcapArgs) -> CmdResult {
    check_out(Some(&a.out), Partial::Appended, &[Some(&a.capture)])?;
    let sm = dsa_sim::io::telemetry_capture::capture_file_to_mcap(&a.capture, a.pwm_hz, &a.out)?;
    if a.json {
        return print_json(&sm, SimError::Mcap);
    }
    outln!(
        "{}: {} bytes, {} frames ({} rejected, {} lost by sequence number), {} status",
        a.capture.display(),
        sm.bytes,
        sm.frames,
        sm.decode_errors,
        sm.lost_frames,
        sm.status_frames
    );
    for (name, w) in [("left", &sm.left), ("right", &sm.right)] {
        if let (Some(first), Some(last)) = (w.first_period, w.last_period) {
            outln!(
                "{name:5} {} samples, periods {first}..={last}{}",
                w.samples,
                if w.restarts > 0 {
                    format!(", {} restarts", w.restarts)
                } else {
                    String::new()
                }
            );
        }
    }
    outln!(
        "wrote {} ({:.3} s at {} Hz)",
        a.out.display(),
        sm.duration_s,
        sm.pwm_hz
    );
    Ok(())
}

fn cmd_identify(a: IdentifyArgs) -> CmdResult {
    use dsa_sim::studies::identify::{identify_file, IdentifyOptions};
    let opts = IdentifyOptions {
        ke_v_s_per_rad: a.ke_v_s_per_rad,
        resistance_ohm: a.resistance_ohm,
        use_current: !a.no_current,
        supply_v: a.supply_v,
        kernel_ms: a.kernel_ms,
        wing: a.wing.clone(),
        ..IdentifyOptions::default()
    };
    check_out(
        a.out.as_deref(),
        Partial::Extension("toml.partial"),
        &[Some(&a.log)],
    )?;
    let id = identify_file(&a.log, &opts)?;
    if let Some(path) = &a.out {
        let robot = id.robot.as_ref().ok_or_else(|| {
            SimError::Request(format!(
                "{}: only parameter groups are identifiable from this log, no robot file written \
                 (pass --ke-v-s-per-rad and --resistance-ohm, or use a log with a current topic)",
                a.log.display()
            ))
        })?;
        write_atomic(
            path,
            Partial::Extension("toml.partial"),
            robot.to_toml().as_bytes(),
        )?;
    }
    if a.json {
        return print_json(&id.report, SimError::Request);
    }
    let r = &id.report;
    let e = &r.excitation;
    outln!(
        "{} log, /{}: {:.2} s at {} Hz, supply {:.2} V; electrical side: {}",
        r.source,
        r.wing,
        e.duration_s,
        r.pwm_hz,
        r.supply_v,
        r.electrical
    );
    outln!(
        "excitation    RMS back-EMF {:.3} V, RMS duty {:.3}, dominant {:.2} Hz, {:.0} % of the power off its harmonics",
        e.rms_back_emf_v,
        e.rms_duty,
        e.dominant_hz,
        100.0 * e.broadband_fraction
    );
    for p in &r.parameters {
        outln!(
            "  {:34} {:>12.6} ± {:<10.3e} {}{}",
            p.name,
            p.value,
            p.ci95,
            p.unit,
            if p.at_bound { "  (at a bound)" } else { "" }
        );
    }
    outln!(
        "fit           R² {:.5}, condition number {:.1}, solver {}, kernel ±{} ms",
        r.r_squared,
        r.condition_number,
        r.solver_status,
        r.kernel_ms
    );
    for n in &r.notes {
        outln!("note          {n}");
    }
    if let Some(path) = &a.out {
        outln!("robot         {}", path.display());
    }
    Ok(())
}

fn cmd_tune(a: TuneArgs) -> CmdResult {
    let sc = a.s.load()?;
    let r = dsa_sim::studies::tune::tune(&sc, a.frequency_hz, a.amplitude_deg)?;
    if a.json {
        return print_json(&r, SimError::Request);
    }
    outln!(
        "target        {:.2} Hz / {:.1}°: {}",
        r.target_frequency_hz,
        r.target_amplitude_deg,
        if r.reachable {
            "reached"
        } else {
            "UNREACHABLE"
        }
    );
    outln!(
        "gains         dsa.mu = {:.3}, dsa.r3_per_s = {:.3}, dsa.kappa = {} (held)",
        r.mu,
        r.r3_per_s,
        r.kappa
    );
    outln!(
        "simulated     {:.2} Hz / {:.1}°, duty at its limit {:.0} % of periods ({} runs)",
        r.result.frequency_hz,
        r.result.amplitude_deg,
        100.0 * r.result.duty_saturated_fraction,
        r.runs.len()
    );
    if let (Some(mc), Some(m)) = (r.mu_threshold, r.hopf_margin) {
        outln!("Hopf margin   μ/μ_c − 1 = {m:.2} (μ_c = {mc:.2} at this r3)");
    }
    outln!("duty headroom {:.2}", r.duty_headroom);
    if !r.message.is_empty() {
        outln!("{}", r.message);
    }
    Ok(())
}

fn cmd_recover(a: RecoverArgs) -> CmdResult {
    check_out(Some(&a.out), Partial::Appended, &[Some(&a.input)])?;
    let sm = dsa_sim::io::recover::recover_file(&a.input, &a.out)?;
    if a.json {
        return print_json(&sm, SimError::Mcap);
    }
    outln!(
        "{}: {} of {} bytes in whole records, {} messages on {} channels, {} metadata records \
         ({}) -> {}",
        a.input.display(),
        sm.bytes_used,
        sm.bytes_read,
        sm.messages,
        sm.channels,
        sm.metadata,
        sm.stopped,
        a.out.display()
    );
    Ok(())
}

fn cmd_keys(a: &KeysArgs) -> CmdResult {
    if a.json {
        let list: Vec<_> = KEYS
            .iter()
            .map(dsa_sim::config::keys::KeyInfo::of)
            .collect();
        return print_json(&list, SimError::Request);
    }
    let mut out = std::io::stdout().lock();
    for k in KEYS {
        let d = match k.default {
            DefaultValue::Num(x) => format!("{x}"),
            DefaultValue::Str(s) => format!("{s:?}"),
            DefaultValue::EmptyList => "[]".to_string(),
        };
        writeln!(
            out,
            "{:34} {:>14}  {} — {}",
            k.key,
            d,
            dsa_sim::config::rules::accepted(k),
            k.doc
        )
        .map_err(Failure::Stdout)?;
    }
    Ok(())
}

fn cmd_completions(a: &CompletionsArgs) -> CmdResult {
    let mut buf = Vec::new();
    clap_complete::generate(a.shell, &mut Cli::command(), "dsa-sim", &mut buf);
    std::io::stdout().write_all(&buf).map_err(Failure::Stdout)
}

// ---- human-readable reports ----

/// `dsa-sim run`'s summary.
fn print_summary(sm: &Summary, p: &Params, wall: f64) -> CmdResult {
    outln!(
        "scenario      {} ({} fidelity, {} mode, {} estimator)",
        sm.name,
        sm.fidelity.name(),
        sm.mode,
        sm.estimator
    );
    outln!(
        "operating pt  μ = {}, r3 = {} 1/s, κ = {}",
        p.dsa.mu,
        p.dsa.r3_per_s,
        p.dsa.kappa
    );
    outln!("frequency     {}", hz(sm.frequency_hz));
    outln!("amplitude     {:.1}° (zero to peak)", sm.amplitude_deg);
    outln!(
        "steady        {} (oscillating: {}, {} cycles, growth {:+.3} 1/s)",
        if sm.converged {
            "converged"
        } else {
            "NOT converged"
        },
        sm.oscillating,
        sm.steady.cycles,
        sm.steady.growth_per_s
    );
    let p = &sm.power;
    outln!(
        "power         electrical {:.3} W = copper {:.3} + diode {:.4} + aero {:.3} + friction {:.3} + stop {:.4} + stored {:+.4} (residual {:.2e})",
        p.electrical_w, p.copper_w, p.diode_w, p.aero_w, p.friction_w, p.stop_w, p.stored_w, p.balance_residual
    );
    outln!("              mechanical (shaft) {:.3} W", p.mechanical_w);
    outln!(
        "estimate      RMS error {:.2} rad/s at the tick, {:.2} rad/s at the samples (RMS speed {:.1} rad/s, {:.0} % fresh)",
        sm.estimate.rms_error_rad_s,
        sm.estimate.rms_error_at_samples_rad_s,
        sm.estimate.rms_speed_rad_s,
        100.0 * sm.estimate.valid_fraction
    );
    outln!(
        "drive         {:.0} % of periods at the duty limit, {} fault ticks",
        100.0 * sm.duty_saturated_fraction,
        sm.fault_ticks
    );
    outln!(
        "simulated     {:.3} s in {:.3} s wall ({:.0}× real time)",
        sm.duration_s,
        wall,
        sm.duration_s / wall.max(1e-9)
    );
    Ok(())
}

/// `dsa-sim stability`'s report.
fn print_stability(r: &StabilityReport) -> CmdResult {
    let m = &r.model;
    outln!(
        "linear model  I = {:.4e} kg·m², b = {:.3e} N·m·s/rad (viscous + Coulomb slope τ_c/ω_c), k = {:.4e} N·m/rad, torque/μ = {:.4e} N·m",
        m.inertia, m.damping, m.stiffness, m.torque_per_mu
    );
    outln!(
        "              μ = {}, r3 = {} 1/s, κ = {}",
        m.mu,
        m.r3,
        m.kappa
    );
    outln!("eigenvalues   (1/s, rad/s)");
    for e in &r.eigenvalues {
        outln!(
            "              {:+12.4} {:+12.4}i   ({:.2} Hz)",
            e.re,
            e.im,
            e.im.abs() / std::f64::consts::TAU
        );
    }
    outln!(
        "rest state    {}",
        if r.unstable {
            "UNSTABLE: the oscillation self-starts"
        } else {
            "stable"
        }
    );
    match (r.mu_threshold, r.threshold_frequency_hz) {
        (Some(mu), Some(f)) => {
            outln!("μ threshold   {mu:.3} at r3 = {} (born at {f:.2} Hz)", m.r3)
        }
        _ => outln!("μ threshold   none: unstable for every μ > 0 at this r3"),
    }
    outln!(
        "r3 thresholds {:?} (1/s, at μ = {})",
        r.r3_thresholds
            .iter()
            .map(|x| (x * 1000.0).round() / 1000.0)
            .collect::<Vec<_>>(),
        m.mu
    );
    outln!(
        "paper Eq. 3   {:.4e} N·m per unit τ_D (b = 0, raw numerator); ours in that limit: {}",
        r.paper_eq3_torque_threshold,
        r.undamped_raw_torque_threshold.map_or_else(
            || "none (unstable for all)".to_string(),
            |x| format!("{x:.4e}")
        )
    );
    Ok(())
}

/// `dsa-sim pair`'s summary.
fn print_pair_summary(sm: &PairSummary) -> CmdResult {
    outln!("coupled       {}", sm.coupled);
    outln!(
        "left          {}, {:.1}°",
        hz(sm.left.frequency_hz),
        sm.left.amplitude_deg
    );
    outln!(
        "right         {}, {:.1}°",
        hz(sm.right.frequency_hz),
        sm.right.amplitude_deg
    );
    outln!(
        "phase φ2−φ1   {:.1}° (before the switch {:.1}°), asymmetry {:.3}, max stretch {:.3} mm",
        sm.phase_difference_deg,
        sm.phase_difference_before_switch_deg,
        sm.asymmetry,
        sm.max_stretch_mm
    );
    Ok(())
}
