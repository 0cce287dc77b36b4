//! `vrpg`: the command-line front end of vrp-guidance.

use anyhow::{bail, Context, Result};
use clap::{Parser, Subcommand};
use std::io::Write as _;
use std::path::PathBuf;
use vrp_bridge::mqtt::BrokerAddr;
use vrp_guidance::fault::{Fault, FaultyGuidance, FaultyInnerLoop, FaultyObserver, ZeroObserver};
use vrp_guidance::scenario::{
    Component, Scenario, GUIDANCE_REGISTRY, INNER_LOOP_REGISTRY, OBSERVER_REGISTRY, PRESETS,
};
use vrp_guidance::sim::Simulation;
use vrp_guidance::sim::{RunSummary, Sample};
use vrp_study::horizon::HorizonStep;
use vrpg::config::{load_scenario, one_line};
use vrpg::limits::{self, MAX_JOBS, MAX_MC_COUNT};
use vrpg::note;
use vrpg::outdir::OutputDir;
use vrpg::outdir::{create_file, write_new_file};
use vrpg::output::CsvRecorder;
use vrpg::term::out;

#[derive(Parser)]
#[command(
    name = "vrpg",
    version,
    about = "VRP guidance and control of underactuated marine vehicles"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Simulate one scenario (a preset name or a TOML file) and write timeseries.csv and summary.json.
    Run(RunArgs),
    /// List scenario presets, vehicles, guidance laws, inner loops and observers.
    Presets,
    /// Parse and validate a scenario file without running it.
    CheckConfig {
        /// The TOML file (or a preset name).
        file: String,
        /// Accept a scenario whose output is above the size limit (see docs/outputs.md).
        #[arg(long = "allow-large")]
        allow_large: bool,
    },
    /// Run the paper's whole simulation study (Sect. 6): scenarios (i) and (ii), the current-speed sweep,
    /// the model-uncertainty Monte Carlo; write metrics, figures and DIR/report.md.
    Reproduce(ReproduceArgs),
    /// Write an animated replay (one self-contained HTML file) of run folders of `vrpg run` (overlaid)
    /// or of a results folder of `vrpg reproduce` (its scenario runs of one current type).
    View(ViewArgs),
    /// Print a preset (or a file, with defaults filled in) as a commented TOML template: each key with
    /// its meaning, unit and range, the optional keys commented out. It runs exactly like its source.
    Show {
        /// Preset name or TOML file.
        scenario: String,
    },
    /// Run a scenario's guidance system against a vehicle on its bus: measurements in, references
    /// out (docs/bridge.md).
    #[command(subcommand)]
    Bridge(BridgeCommand),
    /// The simulator acting as the vehicle on a bus (plant, current, sensors, inner loop), taking
    /// its references from a bridge; writes timeseries.csv and summary.json as `run` does
    /// (docs/bridge.md).
    #[command(name = "sim-vehicle", subcommand)]
    SimVehicle(SimVehicleCommand),
    /// Solve the LNMPC optimal control problem (Eq. 39) at given states (JSON in, JSON out).
    Ocp {
        /// Input JSON: {"settings": {...}, "psid_dot": w, "states": [[x_e, y_e, psi_e], ...]}; every key
        /// with its unit, default and range in docs/ocp-json.md. The output echoes the resolved settings.
        #[arg(long)]
        input: PathBuf,
        /// Output JSON (default: standard output).
        #[arg(long)]
        output: Option<PathBuf>,
    },
}

#[derive(clap::Args)]
struct RunArgs {
    /// Preset name (see `vrpg presets`) or path to a TOML scenario file.
    scenario: String,
    /// Output folder; the run goes to DIR/<run name>/.
    #[arg(long, default_value = "results")]
    out: PathBuf,
    /// Override the guidance law (`guidance.law`).
    #[arg(long, value_parser = registry_values(GUIDANCE_REGISTRY))]
    guidance: Option<String>,
    /// Override the inner loop (`inner_loop.kind`).
    #[arg(long = "inner-loop", value_parser = registry_values(INNER_LOOP_REGISTRY))]
    inner_loop: Option<String>,
    /// Override the vehicle preset (`vehicle.preset`).
    #[arg(long, value_parser = vehicle_values())]
    vehicle: Option<String>,
    /// Override the duration (s).
    #[arg(long, allow_negative_numbers = true)]
    duration: Option<f64>,
    /// Override the seed.
    #[arg(long)]
    seed: Option<u64>,
    /// Override the sideslip observer (`observer.kind`).
    #[arg(long, value_parser = registry_values(OBSERVER_REGISTRY))]
    observer: Option<String>,
    /// Replace an existing run folder (only one vrpg made; see docs/outputs.md).
    #[arg(long)]
    force: bool,
    /// Allow output above the size limit (2 GB; see docs/outputs.md).
    #[arg(long = "allow-large")]
    allow_large: bool,
    /// Test hook (hidden): corrupt a component's output, `COMPONENT:VALUE@CALL` with COMPONENT one of
    /// guidance, inner-loop, observer; VALUE nan, inf, -inf or a number; CALL the zero-based call index.
    #[arg(long = "inject-fault", hide = true)]
    inject_fault: Option<String>,
}

#[derive(Subcommand)]
enum BridgeCommand {
    /// Over an MQTT broker, with a topic map (built-in `blucy` or a file).
    Mqtt(BridgeMqttArgs),
    /// Over ROS 2 (DDS, no ROS installation): nav_msgs/Odometry in, geometry_msgs/Twist out.
    Ros2(BridgeRos2Args),
}

#[derive(Subcommand)]
enum SimVehicleCommand {
    /// Over an MQTT broker, with a topic map (built-in `blucy` or a file).
    Mqtt(SimVehicleMqttArgs),
    /// Over ROS 2 (DDS): publishes nav_msgs/Odometry and /clock, takes TwistStamped.
    Ros2(SimVehicleRos2Args),
}

#[derive(clap::Args)]
struct BridgeRos2Args {
    /// Preset name or TOML scenario file (its guidance part, as `bridge mqtt`).
    scenario: String,
    /// DDS domain id (ROS_DOMAIN_ID), 0-232.
    #[arg(long, value_parser = clap::value_parser!(u16).range(0..=232))]
    domain: u16,
    /// Use only the network interface with this address (repeatable; e.g. 127.0.0.1 for one machine).
    #[arg(long = "interface")]
    interfaces: Vec<std::net::IpAddr>,
    /// Override the guidance law (`guidance.law`).
    #[arg(long, value_parser = registry_values(GUIDANCE_REGISTRY))]
    guidance: Option<String>,
    /// Override the sideslip observer (`observer.kind`).
    #[arg(long, value_parser = registry_values(OBSERVER_REGISTRY))]
    observer: Option<String>,
    /// Override the duration (s): the bridge exits when the vehicle's clock reaches it.
    #[arg(long, allow_negative_numbers = true)]
    duration: Option<f64>,
    /// Age (s, by the vehicle's clock) of the newest measurement beyond which the safe command is out.
    #[arg(long = "stale-after", allow_negative_numbers = true)]
    stale_after: Option<f64>,
    /// Also write the final counters as JSON to this file.
    #[arg(long)]
    stats: Option<PathBuf>,
}

#[derive(clap::Args)]
struct SimVehicleRos2Args {
    /// Preset name or TOML scenario file (the same as the bridge's).
    scenario: String,
    /// DDS domain id (ROS_DOMAIN_ID), 0-232.
    #[arg(long, value_parser = clap::value_parser!(u16).range(0..=232))]
    domain: u16,
    /// Use only the network interface with this address (repeatable; e.g. 127.0.0.1 for one machine).
    #[arg(long = "interface")]
    interfaces: Vec<std::net::IpAddr>,
    /// Output folder; the run goes to DIR/<scenario name>/ (as `vrpg run`).
    #[arg(long, default_value = "results")]
    out: PathBuf,
    /// Override the duration (s).
    #[arg(long, allow_negative_numbers = true)]
    duration: Option<f64>,
    /// Override the seed (current, sensor noise).
    #[arg(long)]
    seed: Option<u64>,
    /// Wall-clock seconds to wait for the bridge's answer at each guidance instant.
    #[arg(
        long = "reply-timeout",
        default_value_t = 1.0,
        allow_negative_numbers = true
    )]
    reply_timeout: f64,
    /// Wall-clock seconds to wait for the bridge's first answer (re-publishing every second).
    #[arg(
        long = "start-timeout",
        default_value_t = 30.0,
        allow_negative_numbers = true
    )]
    start_timeout: f64,
    /// Replace an existing run folder (only one vrpg made; see docs/outputs.md).
    #[arg(long)]
    force: bool,
    /// Allow output above the size limit (2 GB; see docs/outputs.md).
    #[arg(long = "allow-large")]
    allow_large: bool,
}

#[derive(clap::Args)]
struct BridgeMqttArgs {
    /// Preset name or TOML scenario file: the bridge takes its guidance part (path, reference,
    /// input box, observer, law, rates, mission).
    scenario: String,
    /// The broker, HOST:PORT.
    #[arg(long)]
    broker: BrokerAddr,
    /// Topic map: a built-in name (blucy) or a TOML file (docs/bridge.md).
    #[arg(long, default_value = "blucy")]
    map: String,
    /// Override the guidance law (`guidance.law`).
    #[arg(long, value_parser = registry_values(GUIDANCE_REGISTRY))]
    guidance: Option<String>,
    /// Override the sideslip observer (`observer.kind`).
    #[arg(long, value_parser = registry_values(OBSERVER_REGISTRY))]
    observer: Option<String>,
    /// Override the duration (s): the bridge exits when the vehicle's clock reaches it.
    #[arg(long, allow_negative_numbers = true)]
    duration: Option<f64>,
    /// Age (s, by the vehicle's clock) of the newest measurement beyond which the safe command is
    /// published (default: the guidance system's, 2 s at a 0.1 s period).
    #[arg(long = "stale-after", allow_negative_numbers = true)]
    stale_after: Option<f64>,
    /// Wall-clock seconds without a clock tick after which the safe command is published until the
    /// clock resumes.
    #[arg(
        long = "clock-timeout",
        default_value_t = 2.0,
        allow_negative_numbers = true
    )]
    clock_timeout: f64,
    /// MQTT client id (default vrpg-bridge-<pid>).
    #[arg(long = "client-id")]
    client_id: Option<String>,
    /// Also write the final counters as JSON to this file.
    #[arg(long)]
    stats: Option<PathBuf>,
}

#[derive(clap::Args)]
struct SimVehicleMqttArgs {
    /// Preset name or TOML scenario file (the same as the bridge's): the vehicle takes the plant,
    /// current, sensors, inner loop, initial state and duration.
    scenario: String,
    /// The broker, HOST:PORT.
    #[arg(long)]
    broker: BrokerAddr,
    /// Topic map: a built-in name (blucy) or a TOML file (docs/bridge.md).
    #[arg(long, default_value = "blucy")]
    map: String,
    /// Output folder; the run goes to DIR/<scenario name>/ (as `vrpg run`).
    #[arg(long, default_value = "results")]
    out: PathBuf,
    /// Override the duration (s).
    #[arg(long, allow_negative_numbers = true)]
    duration: Option<f64>,
    /// Override the seed (current, sensor noise).
    #[arg(long)]
    seed: Option<u64>,
    /// Wall-clock seconds to wait for the bridge's answer at each guidance instant before keeping the
    /// last references.
    #[arg(
        long = "reply-timeout",
        default_value_t = 1.0,
        allow_negative_numbers = true
    )]
    reply_timeout: f64,
    /// Wall-clock seconds to wait for the bridge's first answer (re-publishing every second).
    #[arg(
        long = "start-timeout",
        default_value_t = 30.0,
        allow_negative_numbers = true
    )]
    start_timeout: f64,
    /// Pace simulated time at this multiple of real time (default: as fast as the bridge answers).
    #[arg(long = "realtime-factor", allow_negative_numbers = true)]
    realtime_factor: Option<f64>,
    /// Test tool: faults injected into the published navigation,
    /// `drop=P,blackout=START+DURATION,garbage=N,nonfinite=N,reorder=N,seed=S` (docs/bridge.md).
    #[arg(long)]
    faults: Option<String>,
    /// MQTT client id (default vrpg-vehicle-<pid>).
    #[arg(long = "client-id")]
    client_id: Option<String>,
    /// Replace an existing run folder (only one vrpg made; see docs/outputs.md).
    #[arg(long)]
    force: bool,
    /// Allow output above the size limit (2 GB; see docs/outputs.md).
    #[arg(long = "allow-large")]
    allow_large: bool,
}

#[derive(clap::Args)]
struct ViewArgs {
    /// RUN_DIR... (folders of `vrpg run`, overlaid) or RESULTS_DIR (a folder of `vrpg reproduce`).
    #[arg(required = true)]
    dirs: Vec<PathBuf>,
    /// Output file (default: RUN_DIR/replay.html, or RESULTS_DIR/replay_<scenario>.html).
    #[arg(long)]
    out: Option<PathBuf>,
    /// For a results folder: which scenario runs, by current type (constant or varying; default the first).
    #[arg(long)]
    scenario: Option<String>,
    /// Replace an existing file that vrpg view did not write.
    #[arg(long)]
    force: bool,
}

/// Which controllers `reproduce` compares.
#[derive(Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum ControllerSet {
    /// The paper's: VRP-PI, LNMPC + AEKF, AO-LOS (NASMC inner loop).
    Paper,
    /// The paper's if every one of its laws is in this build, else the test set (says which).
    Auto,
    /// A fast test set (auxiliary Lyapunov law (43) + PI inner loop); not the paper's controllers.
    Dev,
}

#[derive(clap::Args)]
struct ReproduceArgs {
    /// Output folder (replaced only with --force).
    #[arg(long, default_value = "results")]
    out: PathBuf,
    /// Worker threads, 1-256 (default: the number of CPUs).
    #[arg(long, allow_negative_numbers = true,
          value_parser = clap::value_parser!(i64).range(1..=MAX_JOBS as i64))]
    jobs: Option<i64>,
    /// A quick look (minutes, not hours): 60 s runs (steady state over the last 30 s), V_c in {0, 0.25,
    /// 0.5} m/s, 2 Monte Carlo draws. Not the paper's study.
    #[arg(long)]
    quick: bool,
    /// Replace an existing output folder (only one vrpg made; see docs/outputs.md).
    #[arg(long)]
    force: bool,
    /// Allow output or memory above the size limit (2 GB; see docs/outputs.md).
    #[arg(long = "allow-large")]
    allow_large: bool,
    /// Seed of the Monte Carlo draws and the scenarios (default 1).
    #[arg(long)]
    seed: Option<u64>,
    /// Monte Carlo draws per current type, 1-1000 (default 10; quick 2).
    #[arg(long = "mc-count", allow_negative_numbers = true,
          value_parser = clap::value_parser!(i64).range(1..=MAX_MC_COUNT as i64))]
    mc_count: Option<i64>,
    /// Half-width of the plant inertia and damping perturbation, as a fraction in [0, 0.9]
    /// (default 0.2 = ±20 %).
    #[arg(long = "mc-spread", allow_negative_numbers = true)]
    mc_spread: Option<f64>,
    /// Override the duration of every run (s).
    #[arg(long, allow_negative_numbers = true)]
    duration: Option<f64>,
    /// Also run every other built-in guidance law but the auxiliary law (today Fossen's PLOS, ILOS and
    /// ALOS; see `vrpg presets`) in scenarios (i) and (ii).
    #[arg(long = "with-los")]
    with_los: bool,
    /// Controller set.
    #[arg(long = "controller-set", value_enum, default_value = "paper")]
    controller_set: ControllerSet,
    /// Also run the ablation: the four findings re-evaluated over the paper's unpublished choices
    /// (ablation.md, ablation.html, ablation.csv; see docs/ablation.md).
    #[arg(long)]
    ablation: bool,
    /// No progress output.
    #[arg(long)]
    quiet: bool,
    /// Also compare the controllers on scenario (ii) with noisy sensors (preset
    /// paper-varying-current-noisy) and test the paper's claim about the AEKF's filtering
    /// (report section "Noisy sensors", DIR/noise.json).
    #[arg(long = "with-noise")]
    with_noise: bool,
}

fn main() {
    // Every failure is one line on stderr and a non-zero exit: 2 for a command-line usage error,
    // 1 for anything else (bad scenario, run failure, I/O).
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => match e.kind() {
            clap::error::ErrorKind::DisplayHelp | clap::error::ErrorKind::DisplayVersion => {
                // Help goes to stdout: a closed pipe ends quietly, any other failure is reported.
                match e.print() {
                    Err(io) if io.kind() != std::io::ErrorKind::BrokenPipe => {
                        note!("error: cannot write to standard output: {io}");
                        std::process::exit(1);
                    }
                    _ => std::process::exit(0),
                }
            }
            clap::error::ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand => {
                note!(
                    "error: a subcommand is required: reproduce, run, view, ocp, presets, check-config, show, bridge or sim-vehicle (see 'vrpg --help')"
                );
                std::process::exit(2);
            }
            _ => {
                // clap's message spans lines (the argument names follow on the next line) and ends
                // with usage text; keep the message, folded onto one line.
                let text = e.to_string();
                let msg = text.split("Usage:").next().unwrap_or_default();
                let msg = one_line(
                    msg.replace("For more information, try '--help'.", "")
                        .as_str(),
                );
                let msg = msg.strip_prefix("error: ").unwrap_or(&msg);
                note!("error: {msg} (see 'vrpg --help')");
                std::process::exit(2);
            }
        },
    };
    // rayon's global pool (the figures use it) with an explicit stack: RUST_MIN_STACK must not shrink
    // it. If it cannot start, the commands that need threads report it.
    let _ = rayon::ThreadPoolBuilder::new()
        .stack_size(vrp_study::runner::WORKER_STACK_BYTES)
        .build_global();
    if let Err(e) = real_main(cli) {
        // A closed stdout (e.g. `vrpg presets | head -1`) is not an error worth reporting: end
        // quietly, as coreutils do. (Files already written are complete: see docs/outputs.md.)
        if e.chain().any(|c| {
            c.downcast_ref::<std::io::Error>()
                .is_some_and(|io| io.kind() == std::io::ErrorKind::BrokenPipe)
        }) {
            std::process::exit(0);
        }
        note!("error: {}", one_line(&format!("{e:#}")));
        std::process::exit(1);
    }
}

/// Write to stdout (see [`vrpg::term::out`]), naming stdout in the error.
fn print_out(text: &str) -> Result<()> {
    out(text).context("cannot write to standard output")
}

fn real_main(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Run(args) => run(args),
        Command::Reproduce(args) => reproduce(args),
        Command::View(args) => view(args),
        Command::Presets => print_out(&presets()),
        Command::Bridge(BridgeCommand::Mqtt(args)) => bridge_mqtt(args),
        Command::SimVehicle(SimVehicleCommand::Mqtt(args)) => sim_vehicle_mqtt(args),
        Command::Bridge(BridgeCommand::Ros2(args)) => bridge_ros2(args),
        Command::SimVehicle(SimVehicleCommand::Ros2(args)) => sim_vehicle_ros2(args),
        Command::CheckConfig { file, allow_large } => {
            let s = load_scenario(&file)?;
            // A refusal is the one line printed; the physical warnings follow only a file that passes.
            let est = limits::run_estimate(&s);
            let size_warning = est.check(allow_large)?;
            print_warnings(&s);
            if let Some(w) = size_warning {
                note!("{w}");
            }
            print_out(&format!(
                "{file}: ok (scenario '{}', {} s, guidance {}, inner loop {}; `vrpg run` writes about {})\n",
                s.name,
                s.duration,
                s.guidance.law,
                s.inner_loop.kind,
                limits::human_bytes(est.output_bytes as u64)
            ))
        }
        Command::Ocp { input, output } => {
            if let Some(p) = &output {
                // Refuse before solving: the output must be a file name in an existing folder.
                if p.is_dir() {
                    bail!("--output {}: is a folder; name a file", p.display());
                }
            }
            let text = limits::read_capped(&input, limits::MAX_OCP_INPUT_BYTES, "OCP input file")?;
            let doc = vrpg::ocp::run_json(&text)?;
            let body = serde_json::to_string_pretty(&doc)? + "\n";
            match output {
                Some(p) => vrpg::outdir::write_file_atomic(&p, body.as_bytes())?,
                None => print_out(&body)?,
            }
            Ok(())
        }
        Command::Show { scenario } => {
            // The resolved scenario: the vehicle's coefficients written out, so the printed file runs
            // exactly as the preset does and is the place to edit them.
            let s = load_scenario(&scenario)?
                .resolved()
                .map_err(|e| anyhow::anyhow!("{e}"))?;
            print_out(&vrp_study::template::commented(&s)?)
        }
    }
}

fn presets() -> String {
    use std::fmt::Write;
    let mut s = String::new();
    let mut list = |title: &str, items: &mut dyn Iterator<Item = (String, String)>| {
        let _ = writeln!(s, "{title}");
        for (n, d) in items {
            let _ = writeln!(s, "  {n:<24} {d}");
        }
    };
    let pairs = |l: &'static [(&'static str, &'static str)]| {
        l.iter().map(|(n, d)| (n.to_string(), d.to_string()))
    };
    list("Scenario presets:", &mut pairs(PRESETS));
    list(
        "Vehicles (--vehicle):",
        &mut vrp_guidance::model::VehicleParams::PRESETS
            .iter()
            .filter_map(|n| {
                vrp_guidance::model::VehicleParams::preset(n).map(|p| (n.to_string(), p.provenance))
            }),
    );
    fn entries<T>(r: &'static [Component<T>]) -> impl Iterator<Item = (String, String)> {
        r.iter().map(|c| (c.name.to_string(), c.help.to_string()))
    }
    list(
        "Guidance laws (--guidance):",
        &mut entries(GUIDANCE_REGISTRY),
    );
    list(
        "Inner loops (--inner-loop):",
        &mut entries(INNER_LOOP_REGISTRY),
    );
    list("Observers (--observer):", &mut entries(OBSERVER_REGISTRY));
    s
}

/// Print the scenario's physically doubtful settings (`Scenario::warnings`) on stderr, one line each.
fn print_warnings(s: &Scenario) {
    for w in s.warnings() {
        note!("warning: {}", one_line(&w.to_string()));
    }
}

/// The names of a component registry as the values clap accepts and lists in `--help` (with each
/// entry's description), so the help can never disagree with what `run` builds.
fn registry_values<T>(r: &'static [Component<T>]) -> clap::builder::PossibleValuesParser {
    r.iter()
        .map(|c| clap::builder::PossibleValue::new(c.name).help(c.help))
        .collect::<Vec<_>>()
        .into()
}

/// The vehicle presets as `--vehicle` values, each described by its provenance.
fn vehicle_values() -> clap::builder::PossibleValuesParser {
    vrp_guidance::model::VehicleParams::REGISTRY
        .iter()
        .map(|(name, make)| clap::builder::PossibleValue::new(*name).help(make().provenance))
        .collect::<Vec<_>>()
        .into()
}

/// Parse the hidden `--inject-fault COMPONENT:VALUE@CALL` test hook.
fn parse_fault(spec: &str) -> Result<(String, Fault)> {
    let err = || {
        anyhow::anyhow!(
            "--inject-fault '{spec}': expected COMPONENT:VALUE@CALL, e.g. guidance:nan@100 \
             (COMPONENT guidance | inner-loop | observer; VALUE nan | inf | -inf | a number)"
        )
    };
    let (component, rest) = spec.split_once(':').ok_or_else(err)?;
    let (value, call) = rest.split_once('@').ok_or_else(err)?;
    if !matches!(component, "guidance" | "inner-loop" | "observer") {
        return Err(err());
    }
    let value: f64 = value.parse().map_err(|_| err())?;
    let at_call: u64 = call.parse().map_err(|_| err())?;
    Ok((
        component.to_string(),
        Fault {
            at_call,
            value,
            channel: 0,
            persistent: false,
        },
    ))
}

fn apply_overrides(s: Scenario, a: &RunArgs) -> Result<Scenario> {
    Ok(vrp_study::single::RunOverrides {
        guidance: a.guidance.clone(),
        inner_loop: a.inner_loop.clone(),
        observer: a.observer.clone(),
        vehicle: a.vehicle.clone(),
        duration: a.duration,
        seed: a.seed,
    }
    .apply(s)?)
}

fn run(args: RunArgs) -> Result<()> {
    if args.out.as_os_str().is_empty() {
        bail!("--out must name a folder (it is empty)");
    }
    let scn = apply_overrides(load_scenario(&args.scenario)?, &args)?;
    // `run` writes one folder per run: the name (a valid relative path, see validate_name) must be
    // a single component here, so OUT/NAME and its hidden work folder are siblings inside OUT.
    if scn.name.contains('/') {
        bail!(
            "name: {:?} contains '/'; vrpg run uses the name as one folder name inside --out",
            scn.name
        );
    }
    // The folder is named after the scenario; with `--guidance` it is `<name>-<law>`, so one scenario
    // run with several laws into the same --out does not collide (README "Using it").
    let folder = match &args.guidance {
        Some(law) => format!("{}-{law}", scn.name),
        None => scn.name.clone(),
    };
    // Every check before any work (docs/outputs.md): the folder rules, the bounds, the components.
    let dir = args.out.join(&folder);
    vrpg::outdir::precheck(&dir, args.force)?;
    if let Some(w) = limits::run_estimate(&scn).check(args.allow_large)? {
        note!("{w}");
    }
    let mut parts = scn.parts().map_err(|e| anyhow::anyhow!("{e}"))?;
    if let Some(spec) = &args.inject_fault {
        let (component, fault) = parse_fault(spec)?;
        match component.as_str() {
            "guidance" => parts.guidance = Box::new(FaultyGuidance::new(parts.guidance, fault)),
            "inner-loop" => parts.inner = Box::new(FaultyInnerLoop::new(parts.inner, fault)),
            _ => {
                let obs = parts
                    .observer
                    .take()
                    .unwrap_or_else(|| Box::new(ZeroObserver));
                parts.observer = Some(Box::new(FaultyObserver::new(obs, fault)));
            }
        }
        note!("test hook: injecting {fault:?} into the {component}");
    }
    let mut sim = Simulation::new(parts).map_err(|e| anyhow::anyhow!("{e}"))?;
    record_run(&scn, &dir, args.force, &mut sim, &mut |sim, tee, stop| {
        let (summary, horizon) =
            vrp_study::horizon::run_with_horizon(sim, &scn, scn.duration, &mut &mut *tee, |_| {
                stop()
            })?;
        Ok(Driven {
            summary,
            horizon,
            extra: None,
        })
    })
}

/// What a run's driver hands back to [`record_run`].
struct Driven {
    summary: RunSummary,
    horizon: Vec<HorizonStep>,
    /// Added to summary.json under its key.
    extra: Option<(&'static str, serde_json::Value)>,
}

/// A run's driver: runs `sim` into the recorder, asking `stop` after every plant step (a failed write
/// stops the run at once).
type Driver<'a> =
    dyn FnMut(&mut Simulation, &mut dyn FnMut(&Sample), &dyn Fn() -> bool) -> Result<Driven> + 'a;

/// Everything `vrpg run` writes for one run into `dir`, shared with `vrpg sim-vehicle` (one code
/// path for the output rules, docs/outputs.md): the folder claimed through `OutputDir`, timeseries.csv
/// and solver_timing.csv, horizon.csv when there is one, summary.json; committed only when complete.
fn record_run(
    scn: &Scenario,
    dir: &std::path::Path,
    force: bool,
    sim: &mut Simulation,
    drive: &mut Driver<'_>,
) -> Result<()> {
    let outdir = OutputDir::claim(dir, "run", force)?;
    note!("scenario {}: {}", scn.name, sim.current().describe());
    note!(
        "vehicle {}, guidance {}, inner loop {}, observer {}, {} s",
        scn.vehicle.preset,
        scn.guidance.law,
        scn.inner_loop.kind,
        scn.observer.kind,
        scn.duration
    );
    print_warnings(scn);
    let vehicle = sim.plant().params().clone();
    let tmp = outdir.staging();
    let ts_path = tmp.join("timeseries.csv");
    let timing_path = tmp.join("solver_timing.csv");
    let file =
        create_file(&ts_path).with_context(|| format!("cannot create {}", ts_path.display()))?;
    let timing = create_file(&timing_path)
        .with_context(|| format!("cannot create {}", timing_path.display()))?;
    let mut rec = CsvRecorder::with_timing(file, timing)
        .with_context(|| format!("cannot write {}", ts_path.display()))?;
    // Keep the samples for the run's indices (core `metrics`, as `reproduce` computes them) unless the
    // record would be too long to hold.
    let keep = vrp_study::single::keeps_samples(scn);
    let mut samples: Vec<vrp_guidance::sim::Sample> = Vec::new();
    let failed = std::cell::Cell::new(false);
    let mut tee = |s: &vrp_guidance::sim::Sample| {
        vrp_guidance::sim::Recorder::record(&mut rec, s);
        failed.set(rec.failed());
        if keep {
            samples.push(*s);
        }
    };
    // A failed write (disk full) stops the run at once instead of at the end.
    let Driven {
        summary,
        horizon,
        extra,
    } = drive(sim, &mut tee, &|| failed.get()).map_err(|e| {
        anyhow::anyhow!(
            "run '{}' failed: {e:#}; nothing written to {}",
            scn.name,
            dir.display()
        )
    })?;
    if let Err(e) = rec.flush() {
        let path = if rec.timing_failed() {
            &timing_path
        } else {
            &ts_path
        };
        return Err(e).with_context(|| {
            format!(
                "cannot write {} (the run stopped at t = {} s; nothing written to {})",
                path.display(),
                sim.time(),
                dir.display()
            )
        });
    }
    let (_, rows) = rec
        .finish()
        .with_context(|| format!("cannot write {}", ts_path.display()))?;
    if !horizon.is_empty() {
        let path = tmp.join("horizon.csv");
        let f = create_file(&path).with_context(|| format!("cannot create {}", path.display()))?;
        vrp_study::horizon::write_csv(f, &horizon)
            .and_then(|mut w| w.flush())
            .with_context(|| format!("cannot write {}", path.display()))?;
    }
    let metrics = vrp_study::single::metrics_entry(scn, keep.then_some(samples.as_slice()))?;
    drop(samples);
    let mut json = vrp_study::single::summary_document(
        scn,
        &summary,
        rows,
        sim.last_sample(),
        metrics,
        &vehicle,
    )?;
    if let (Some((key, value)), Some(obj)) = (extra, json.as_object_mut()) {
        obj.insert(key.into(), value);
    }
    write_new_file(
        &tmp.join("summary.json"),
        (serde_json::to_string_pretty(&json)? + "\n").as_bytes(),
    )?;
    outdir.commit()?;
    note!("wrote {}", dir.display());
    Ok(())
}

/// SIGINT and SIGTERM set the returned flag (the bridge and the simulated vehicle poll it).
fn shutdown_flag() -> Result<std::sync::Arc<std::sync::atomic::AtomicBool>> {
    let flag = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    for sig in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM] {
        signal_hook::flag::register(sig, flag.clone())
            .context("cannot install the SIGINT/SIGTERM handler")?;
    }
    Ok(flag)
}

fn require_seconds(flag: &str, v: f64, lo: f64, hi: f64) -> Result<std::time::Duration> {
    if !(v.is_finite() && (lo..=hi).contains(&v)) {
        bail!("{flag} {v}: must be in [{lo}, {hi}] s");
    }
    Ok(std::time::Duration::from_secs_f64(v))
}

fn bridge_mqtt(a: BridgeMqttArgs) -> Result<()> {
    use vrp_bridge::bridge::{guidance_system, scenario_datum, Bridge};
    use vrp_bridge::mqtt::{run_bridge, BridgeEnd, BridgeRun, MqttLink, RateLog, TickTimes};
    let mut scn = load_scenario(&a.scenario)?;
    if let Some(g) = &a.guidance {
        scn.guidance.law = g.clone();
    }
    if let Some(o) = &a.observer {
        scn.observer.kind = o.clone();
    }
    if let Some(d) = a.duration {
        scn.duration = d;
    }
    scn.validate().map_err(|e| anyhow::anyhow!("{e}"))?;
    let clock_timeout = require_seconds("--clock-timeout", a.clock_timeout, 0.1, 3600.0)?;
    let map = vrp_bridge::map::TopicMap::load(&a.map)?;
    let datum = map.datum(scenario_datum(&scn))?;
    let system = guidance_system(&scn, a.stale_after).map_err(|e| anyhow::anyhow!("{e}"))?;
    if let Some(p) = &a.stats {
        if p.is_dir() {
            bail!("--stats {}: is a folder; name a file", p.display());
        }
    }
    let shutdown = shutdown_flag()?;
    let mut bridge = Bridge::new(system, map, datum);
    let id = a
        .client_id
        .clone()
        .unwrap_or_else(|| format!("vrpg-bridge-{}", std::process::id()));
    let mut link = MqttLink::new(
        &a.broker,
        &id,
        bridge.subscriptions(),
        RateLog::stderr("vrpg bridge: "),
    );
    let s = bridge.system().settings();
    note!(
        "vrpg bridge: scenario {}, guidance {}, observer {}, map {} on {} (stale after {} s, ends at t = {} s by the vehicle's clock)",
        scn.name,
        scn.guidance.law,
        scn.observer.kind,
        bridge.map().name,
        a.broker,
        s.stale_after,
        scn.duration
    );
    let run = BridgeRun {
        end_time: scn.duration,
        shutdown,
        clock_timeout,
    };
    let mut times = TickTimes::default();
    let end = run_bridge(&mut bridge, &mut link, &run, &mut times)
        .map_err(|e| anyhow::anyhow!("bridge stopped: {e}"))?;
    link.close(std::time::Duration::from_secs(2));
    let pct = |p| vrp_bridge::mqtt::percentile(&times.0, p);
    let stats = serde_json::json!({
        "end": format!("{end:?}"),
        "clock_s": bridge.clock(),
        "counters": bridge.stats(),
        "link": link.stats,
        "tick_processing_us": {"p50": pct(0.5), "p99": pct(0.99), "max": pct(1.0), "ticks": times.0.len()},
        "peak_rss_kb": vrp_bridge::mqtt::peak_rss_kb(),
    });
    note!(
        "vrpg bridge: {} ({})",
        match end {
            BridgeEnd::MissionOver => "mission over by the vehicle's clock",
            BridgeEnd::MissionComplete => "mission complete",
            BridgeEnd::Signal => "stopped by a signal",
        },
        serde_json::to_string(&stats)?
    );
    if let Some(p) = &a.stats {
        vrpg::outdir::write_file_atomic(
            p,
            (serde_json::to_string_pretty(&stats)? + "\n").as_bytes(),
        )?;
    }
    Ok(())
}

fn sim_vehicle_mqtt(a: SimVehicleMqttArgs) -> Result<()> {
    use vrp_bridge::mqtt::{MqttLink, MqttVehicle, RateLog};
    use vrp_bridge::vehicle::{FaultInjector, NavFaults, VehicleTopics};
    if a.out.as_os_str().is_empty() {
        bail!("--out must name a folder (it is empty)");
    }
    let mut scn = load_scenario(&a.scenario)?;
    if let Some(d) = a.duration {
        scn.duration = d;
    }
    if let Some(seed) = a.seed {
        scn.seed = seed;
    }
    scn.validate().map_err(|e| anyhow::anyhow!("{e}"))?;
    if scn.name.contains('/') {
        bail!(
            "name: {:?} contains '/'; vrpg sim-vehicle uses the name as one folder name inside --out",
            scn.name
        );
    }
    let reply = require_seconds("--reply-timeout", a.reply_timeout, 0.001, 3600.0)?;
    let start = require_seconds("--start-timeout", a.start_timeout, 0.001, 3600.0)?;
    if let Some(f) = a.realtime_factor {
        if !(f.is_finite() && (1e-3..=1e4).contains(&f)) {
            bail!("--realtime-factor {f}: must be in [0.001, 10000]");
        }
    }
    let faults = match &a.faults {
        Some(spec) => Some(NavFaults::parse(spec).map_err(|e| anyhow::anyhow!(e))?),
        None => None,
    };
    let map = vrp_bridge::map::TopicMap::load(&a.map)?;
    let datum = map.datum(vrp_bridge::bridge::scenario_datum(&scn))?;
    // Every check before any work (docs/outputs.md).
    let dir = a.out.join(&scn.name);
    vrpg::outdir::precheck(&dir, a.force)?;
    if let Some(w) = limits::run_estimate(&scn).check(a.allow_large)? {
        note!("{w}");
    }
    let mut sim = scn.build().map_err(|e| anyhow::anyhow!("{e}"))?;
    let shutdown = shutdown_flag()?;
    let topics = VehicleTopics::new(map, datum);
    let id = a
        .client_id
        .clone()
        .unwrap_or_else(|| format!("vrpg-vehicle-{}", std::process::id()));
    let link = MqttLink::new(
        &a.broker,
        &id,
        topics.subscriptions(),
        RateLog::stderr("vrpg sim-vehicle: "),
    );
    if let Some(f) = &faults {
        note!("vrpg sim-vehicle: injecting faults into the navigation: {f:?}");
    }
    let mut vehicle = MqttVehicle::new(
        link,
        topics,
        faults.map(FaultInjector::new),
        reply,
        start,
        a.realtime_factor,
        shutdown.clone(),
    );
    note!("vrpg sim-vehicle: on {} with map {}", a.broker, a.map);
    let duration = scn.duration;
    let plant_dt = scn.rates.plant_dt;
    record_run(&scn, &dir, a.force, &mut sim, &mut |sim, tee, stop| {
        let n = (duration / plant_dt).round() as u64;
        for _ in 0..n {
            sim.step_remote(&mut &mut *tee, &mut vehicle)?;
            if stop() {
                break;
            }
            if shutdown.load(std::sync::atomic::Ordering::Relaxed) {
                bail!("stopped by a signal at t = {:.3} s", sim.time());
            }
        }
        vehicle.finish(sim.time());
        let pct = |p| vrp_bridge::mqtt::percentile(&vehicle.latency_us, p);
        let extra = serde_json::json!({
            "transport": "mqtt",
            "link": vehicle.stats,
            "connection": vehicle.link_stats(),
            "faults": vehicle.fault_counts(),
            "round_trip_us": {"p50": pct(0.5), "p99": pct(0.99), "max": pct(1.0)},
        });
        note!("vrpg sim-vehicle: {}", serde_json::to_string(&extra)?);
        Ok(Driven {
            summary: *sim.summary(),
            horizon: Vec::new(),
            extra: Some(("bus", extra)),
        })
    })
}

fn bridge_ros2(a: BridgeRos2Args) -> Result<()> {
    use vrp_bridge::ros2::{run_bridge, Ros2Core, Ros2Node, Ros2Topics, Side};
    let mut scn = load_scenario(&a.scenario)?;
    if let Some(g) = &a.guidance {
        scn.guidance.law = g.clone();
    }
    if let Some(o) = &a.observer {
        scn.observer.kind = o.clone();
    }
    if let Some(d) = a.duration {
        scn.duration = d;
    }
    scn.validate().map_err(|e| anyhow::anyhow!("{e}"))?;
    let system = vrp_bridge::bridge::guidance_system(&scn, a.stale_after)
        .map_err(|e| anyhow::anyhow!("{e}"))?;
    if let Some(p) = &a.stats {
        if p.is_dir() {
            bail!("--stats {}: is a folder; name a file", p.display());
        }
    }
    let shutdown = shutdown_flag()?;
    let mut node = Ros2Node::new(
        a.domain,
        &a.interfaces,
        &Ros2Topics::default(),
        Side::Bridge,
    )?;
    let mut core = Ros2Core::new(system);
    note!(
        "vrpg bridge: scenario {}, guidance {}, observer {}, ROS 2 domain {} (/odom in, /cmd_vel and /cmd_vel_stamped out; ends at t = {} s by /clock)",
        scn.name,
        scn.guidance.law,
        scn.observer.kind,
        a.domain,
        scn.duration
    );
    let mut times = Vec::new();
    let end = run_bridge(&mut core, &mut node, scn.duration, &shutdown, &mut times)
        .map_err(|e| anyhow::anyhow!("bridge stopped: {e}"))?;
    // Give the last writes time to leave.
    std::thread::sleep(std::time::Duration::from_millis(200));
    let pct = |p| vrp_bridge::mqtt::percentile(&times, p);
    let stats = serde_json::json!({
        "end": format!("{end:?}"),
        "counters": core.stats(),
        "tick_processing_us": {"p50": pct(0.5), "p99": pct(0.99), "max": pct(1.0), "ticks": times.len()},
        "peak_rss_kb": vrp_bridge::mqtt::peak_rss_kb(),
    });
    note!("vrpg bridge: {end:?} ({})", serde_json::to_string(&stats)?);
    if let Some(p) = &a.stats {
        vrpg::outdir::write_file_atomic(
            p,
            (serde_json::to_string_pretty(&stats)? + "\n").as_bytes(),
        )?;
    }
    Ok(())
}

fn sim_vehicle_ros2(a: SimVehicleRos2Args) -> Result<()> {
    use vrp_bridge::ros2::{Ros2Node, Ros2Topics, Ros2Vehicle, Side};
    if a.out.as_os_str().is_empty() {
        bail!("--out must name a folder (it is empty)");
    }
    let mut scn = load_scenario(&a.scenario)?;
    if let Some(d) = a.duration {
        scn.duration = d;
    }
    if let Some(seed) = a.seed {
        scn.seed = seed;
    }
    scn.validate().map_err(|e| anyhow::anyhow!("{e}"))?;
    if scn.name.contains('/') {
        bail!(
            "name: {:?} contains '/'; vrpg sim-vehicle uses the name as one folder name inside --out",
            scn.name
        );
    }
    let reply = require_seconds("--reply-timeout", a.reply_timeout, 0.001, 3600.0)?;
    let start = require_seconds("--start-timeout", a.start_timeout, 0.001, 3600.0)?;
    let dir = a.out.join(&scn.name);
    vrpg::outdir::precheck(&dir, a.force)?;
    if let Some(w) = limits::run_estimate(&scn).check(a.allow_large)? {
        note!("{w}");
    }
    let mut sim = scn.build().map_err(|e| anyhow::anyhow!("{e}"))?;
    let shutdown = shutdown_flag()?;
    let node = Ros2Node::new(
        a.domain,
        &a.interfaces,
        &Ros2Topics::default(),
        Side::Vehicle,
    )?;
    let mut vehicle = Ros2Vehicle::new(node, reply, start, shutdown.clone());
    note!("vrpg sim-vehicle: ROS 2 domain {}", a.domain);
    let duration = scn.duration;
    let plant_dt = scn.rates.plant_dt;
    record_run(&scn, &dir, a.force, &mut sim, &mut |sim, tee, stop| {
        let n = (duration / plant_dt).round() as u64;
        for _ in 0..n {
            sim.step_remote(&mut &mut *tee, &mut vehicle)?;
            if stop() {
                break;
            }
            if shutdown.load(std::sync::atomic::Ordering::Relaxed) {
                bail!("stopped by a signal at t = {:.3} s", sim.time());
            }
        }
        vehicle.finish(sim.time());
        let pct = |p| vrp_bridge::mqtt::percentile(&vehicle.latency_us, p);
        let extra = serde_json::json!({
            "transport": "ros2",
            "link": vehicle.stats,
            "write_errors": vehicle.write_errors,
            "round_trip_us": {"p50": pct(0.5), "p99": pct(0.99), "max": pct(1.0)},
        });
        note!("vrpg sim-vehicle: {}", serde_json::to_string(&extra)?);
        Ok(Driven {
            summary: *sim.summary(),
            horizon: Vec::new(),
            extra: Some(("bus", extra)),
        })
    })
}

fn view(a: ViewArgs) -> Result<()> {
    use vrpg::view::{classify, load, replay_html, write_page, Source};
    let source = classify(&a.dirs, a.scenario.as_deref())?;
    let out = match (&a.out, &source) {
        (Some(o), _) => o.clone(),
        (None, Source::Runs(d)) => d[0].join("replay.html"),
        (None, Source::Results(d, c)) => d.join(format!("replay_{c}.html")),
    };
    if let Source::Results(_, c) = &source {
        if a.scenario.is_none() {
            note!("view: scenario runs under the {c} current (choose with --scenario)");
        }
    }
    let (title, runs) = load(&source)?;
    let html = replay_html(&title, &runs)?;
    write_page(&out, &html, a.force)?;
    note!(
        "wrote {} ({} runs, {:.1} MB)",
        out.display(),
        runs.len(),
        html.len() as f64 / 1e6
    );
    Ok(())
}

fn reproduce(a: ReproduceArgs) -> Result<()> {
    use vrpg::study::{dev_set, paper_set, Study, StudySettings};
    // The folder rules first (docs/outputs.md): refuse before any work.
    vrpg::outdir::precheck(&a.out, a.force)?;
    let mut st = if a.quick {
        StudySettings::quick()
    } else {
        StudySettings::full()
    };
    if let Some(s) = a.seed {
        st.seed = s;
    }
    if let Some(n) = a.mc_count {
        st.mc_count = n as usize;
    }
    if let Some(f) = a.mc_spread {
        st.mc_mass_spread = f;
        st.mc_damping_spread = f;
    }
    if let Some(d) = a.duration {
        st.duration = d;
    }
    let study = match a.controller_set {
        ControllerSet::Paper => Study::new(st, paper_set(a.with_los))?,
        ControllerSet::Dev => Study::new(st, dev_set())?,
        ControllerSet::Auto => match Study::new(st.clone(), paper_set(a.with_los)) {
            Ok(s) => {
                note!("reproduce: controller set: paper");
                s
            }
            Err(e) => {
                note!("reproduce: the paper's controller set is not available ({e:#});\nreproduce: controller set: dev (test set, not the paper's controllers)");
                Study::new(st, dev_set())?
            }
        },
    };
    let jobs = match a.jobs {
        Some(j) => j as usize,
        None => std::thread::available_parallelism()
            .map(|n| n.get())
            .unwrap_or(1)
            .min(MAX_JOBS as usize),
    };
    let opts = vrpg::reproduce::RunOptions {
        out: a.out.clone(),
        jobs,
        force: a.force,
        progress: !a.quiet,
        allow_large: a.allow_large,
        ablation: a.ablation,
        with_noise: a.with_noise,
    };
    if let Some(w) = vrpg::reproduce::preflight(&study, &opts)? {
        note!("reproduce: {w}");
    }
    if !a.quiet {
        for kind in vrpg::study::CurrentKind::ALL {
            let s = Scenario::preset(kind.preset()).map_err(|e| anyhow::anyhow!("{e}"))?;
            let c = s
                .current
                .build(s.seed)
                .map_err(|e| anyhow::anyhow!("{e}"))?;
            note!("reproduce: {}: {}", kind.words(), c.describe());
        }
        note!(
            "reproduce: {} controllers, {} runs ({:.0} s simulated), {} threads -> {}",
            study.controllers.len(),
            study.jobs.len(),
            study.simulated_seconds(),
            jobs,
            a.out.display()
        );
    }
    let (_, wall) = vrpg::reproduce::run_study(&study, &opts)?;
    if !a.quiet {
        note!(
            "reproduce: done in {:.2} s; report: {}",
            wall.as_secs_f64(),
            a.out.join("report.md").display()
        );
    }
    Ok(())
}
