//! Measure the LNMPC's formulations in closed loop: the chatter index, saturation and tracking of
//! scenarios (i) and (ii) for the paper's Eq. (39) and candidates of the smooth formulation, beside
//! VRP-PI in the same run (the measurements behind `docs/solver.md`, "The smooth formulation").
//!
//! ```sh
//! cargo run --release -p vrp-guidance --example lnmpc_formulations
//! cargo run --release -p vrp-guidance --example lnmpc_formulations -- paper 'wu=10,wr=1' 'w=1,qxy=5'
//! cargo run --release -p vrp-guidance --example lnmpc_formulations -- vc=0.4 default before:wu=5,qxy=50,mr=0,slack=0,rate=off
//! ```
//!
//! A candidate is a comma-separated list of keys, applied to the default `[guidance.lnmpc]` (the
//! smooth formulation), optionally named `LABEL:keys`: `paper` (formulation = paper: Eq. 39), `w=`
//! (both input-rate weights), `side=angle|drift` (sideslip_prediction), `wu=`, `wr=` (one of them), `qxy=` (the x_e, y_e entries of the smooth
//! formulation's Q, q_diag + added_q_diag), `margin=`, `mu=`, `mr=` (clf_reference_margin, both or
//! one), `slack=` (clf_slack), `rate=A` (input_rate_limit [A, 2A]; `rate=off` removes the stage-0
//! rate box, without the key the scenario fills in the vehicle's), `rater=` (only the ṙ limit,
//! rad/s²), `dev` (cost_form = deviation), `term=` (terminal_diag, all three entries), `qx=`,
//! `qy=`, `qpsi=` (one entry of Q; `qpsi` below the paper's 8 lowers q_diag itself), `n=`
//! (horizon_steps), `tol=` (tolerance), `obs=` (the LNMPC run's observer: `aekf`, `none`,
//! `measured`, or `aekf/RHO` for the AEKF with ρ_β = RHO); an argument `vc=V` runs every candidate
//! at current speed V (m/s) instead of the presets' 0.3, and the arguments `phiu=`, `ku=`, `gdu=`
//! (the NASMC's φ_u, k_u, γ_Du) and `umax=` (the input box's u_max) change every run, VRP-PI's
//! too; a trailing `,dump=PATH` writes the time series to `PATH-i.csv` and `PATH-ii.csv`, and
//! VRP-PI's to `PATH-pi-i.csv`, `PATH-pi-ii.csv`. The column "after 30 s" is
//! `RunMetrics::sat_fraction_surge_after_transient` (τ_X at its limit after the chatter index's
//! transient). Without arguments: the paper's formulation and the default. The previous default (before "Strong currents" in `docs/solver.md`) is
//! `before:wu=5,qxy=50,mr=0,slack=0,rate=off`. Runs both presets (370 s each) per candidate,
//! about 1.5 s per candidate on one core.
//!
//! The candidates measured while choosing the default and dropped (a relaxed or softened stage-0
//! CLF constraint, an input-acceleration penalty) are in `docs/solver.md` with the commit whose
//! version of this example has their keys.

use std::error::Error;
use vrp_guidance::metrics::{MetricsSettings, RunMetrics};
use vrp_guidance::scenario::Scenario;
use vrp_guidance::sim::MemoryRecorder;
use vrp_guidance::solver::{Formulation, LnmpcSettings, SideslipPrediction};

thread_local! {
    static VC: std::cell::Cell<Option<f64>> = const { std::cell::Cell::new(None) };
    /// The `phiu=`, `ku=`, `gdu=` arguments (NASMC φ_u, k_u, γ_Du) and `umax=` (input box): every
    /// run, VRP-PI's too.
    static GLOBALS: std::cell::Cell<[Option<f64>; 4]> = const { std::cell::Cell::new([None; 4]) };
    /// The observer of the LNMPC runs (`obs=` key of a candidate), `None`: the preset's.
    static OBS: std::cell::RefCell<Option<String>> = const { std::cell::RefCell::new(None) };
}

fn parse(spec: &str) -> Result<LnmpcSettings, Box<dyn Error>> {
    let mut s = LnmpcSettings::default();
    OBS.with(|o| *o.borrow_mut() = None);
    let spec = spec
        .split(',')
        .filter(|kv| !kv.starts_with("vc="))
        .collect::<Vec<_>>()
        .join(",");
    for kv in spec.split(',').filter(|x| !x.is_empty()) {
        let (k, v) = kv.split_once('=').unwrap_or((kv, ""));
        let num = || v.parse::<f64>();
        match k {
            "paper" => s.formulation = Formulation::Paper,
            "obs" => OBS.with(|o| *o.borrow_mut() = Some(v.to_string())),
            "default" => {}
            // How the prediction carries the sideslip: `side=angle` (β̂, Eq. 36) or `side=drift`.
            "side" if v == "angle" => s.sideslip_prediction = SideslipPrediction::Angle,
            "side" if v == "drift" => s.sideslip_prediction = SideslipPrediction::Drift,
            "w" => s.increment_weight = [num()?; 2],
            "wu" => s.increment_weight[0] = num()?,
            "wr" => s.increment_weight[1] = num()?,
            "slack" => s.clf_slack = num()?,
            "tol" => s.tolerance = num()?,
            "n" => s.horizon_steps = num()? as usize,
            // The stage-0 rate box: u̇ limit (m/s²), ṙ limit twice that (rad/s², Blucy's ratio);
            // `rate=off` removes it (without `rate` the scenario fills in the vehicle's).
            "rate" if v == "off" => s.input_rate_limit = Some([1e6; 2]),
            "rate" => s.input_rate_limit = Some([num()?, 2.0 * num()?]),
            // Only ṙ's limit (rad/s²); u̇'s is Blucy's full-thrust 100 N / 241.9 kg.
            "rater" => s.input_rate_limit = Some([100.0 / 241.9, num()?]),
            "margin" => s.clf_reference_margin = [num()?; 2],
            "mu" => s.clf_reference_margin[0] = num()?,
            "mr" => s.clf_reference_margin[1] = num()?,
            "dev" => s.cost_form = vrp_guidance::solver::CostForm::Deviation,
            "term" => s.terminal_diag = Some([num()?; 3]),
            // One entry of the smooth formulation's Q (q_diag + added_q_diag).
            "qx" => s.added_q_diag[0] = num()? - s.q_diag[0],
            "qy" => s.added_q_diag[1] = num()? - s.q_diag[1],
            "qpsi" => {
                // Below the paper's q_diag the paper's weight itself is lowered.
                let q = num()?;
                s.q_diag[2] = s.q_diag[2].min(q);
                s.added_q_diag[2] = q - s.q_diag[2];
            }
            "qxy" => {
                // The x_e, y_e entries of the smooth formulation's Q (q_diag + added_q_diag).
                let q = num()?;
                s.added_q_diag[0] = q - s.q_diag[0];
                s.added_q_diag[1] = q - s.q_diag[1];
            }
            _ => return Err(format!("unknown key '{k}'").into()),
        }
    }
    Ok(s)
}

/// The metrics of one run and the mean solver iterations per guidance step (0 without a solver).
type Measured = (RunMetrics, f64);

/// One run of `preset` with `law`, its time series written to `dump` when given.
fn run_dump(
    preset: &str,
    law: &str,
    lnmpc: Option<&LnmpcSettings>,
    dump: Option<&str>,
) -> Result<Measured, Box<dyn Error>> {
    let mut sc = Scenario::preset(preset)?;
    if let Some(v) = VC.with(|c| c.get()) {
        sc.current = sc.current.with_speed(v);
    }
    sc.guidance.law = law.into();
    let [phi_u, k_u, gamma_d_u, u_max] = GLOBALS.with(|c| c.get());
    sc.input_box.u_max = u_max.unwrap_or(sc.input_box.u_max);
    let n = &mut sc.inner_loop.nasmc;
    n.phi_u = phi_u.unwrap_or(n.phi_u);
    n.k_u = k_u.unwrap_or(n.k_u);
    n.gamma_d_u = gamma_d_u.unwrap_or(n.gamma_d_u);
    if let Some(l) = lnmpc {
        sc.guidance.lnmpc = l.clone();
        if let Some(o) = OBS.with(|o| o.borrow().clone()) {
            // `obs=NAME` (aekf | none | measured), `obs=aekf/RHO` the AEKF with ρ_β = RHO (1/s).
            match o.split_once('/') {
                Some((k, rho)) => {
                    sc.observer.kind = k.into();
                    sc.observer.aekf.rho_beta = rho.parse()?;
                }
                None => sc.observer.kind = o,
            }
        }
    } else {
        sc.observer.kind = "none".into();
    }
    let mut sim = sc.build()?;
    let mut rec = MemoryRecorder::default();
    sim.run_for(sc.duration, &mut rec)?;
    if let Some(path) = dump {
        use std::fmt::Write;
        let mut f =
            String::from("t,u_ref,r_ref,tau_x,tau_n,x_e,y_e,psi_e,clf_active,iterations,u,r,v,beta_true,beta_hat,current_dir,gamma_d,s_u,adaptive_max\n");
        for x in &rec.samples {
            writeln!(
                f,
                "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
                x.t,
                x.command.u_ref,
                x.command.r_ref,
                x.tau.surge,
                x.tau.yaw,
                x.errors.x_e,
                x.errors.y_e,
                x.errors.psi_e,
                x.guidance.clf_active.unwrap_or(false) as u8,
                x.guidance.iterations.unwrap_or(0),
                x.nu[0],
                x.nu[2],
                x.nu[1],
                x.beta_true,
                x.beta_hat.unwrap_or(f64::NAN),
                x.current.direction,
                x.errors.gamma_d,
                x.inner.s_u,
                x.inner.adaptive_max
            )?;
        }
        std::fs::write(path, f)?;
    }
    let iterations: u64 = rec
        .samples
        .iter()
        .map(|x| x.guidance.iterations.unwrap_or(0) as u64)
        .sum();
    Ok((
        RunMetrics::compute(&rec.samples, &MetricsSettings::default())?,
        iterations as f64 / rec.samples.len().max(1) as f64,
    ))
}

fn main() -> Result<(), Box<dyn Error>> {
    let mut specs: Vec<String> = std::env::args().skip(1).collect();
    // `vc=V` as an argument of its own: every run at current speed V (m/s) instead of the presets' 0.3.
    let vc: Option<f64> = specs
        .iter()
        .find_map(|a| a.strip_prefix("vc=")?.parse().ok());
    specs.retain(|a| !a.starts_with("vc="));
    VC.with(|c| c.set(vc));
    // `phiu=`, `ku=`, `gdu=` as arguments of their own: the NASMC's φ_u, k_u, γ_Du in every run.
    let global = |key: &str| specs.iter().find_map(|a| a.strip_prefix(key)?.parse().ok());
    let nasmc = [
        global("phiu="),
        global("ku="),
        global("gdu="),
        global("umax="),
    ];
    GLOBALS.with(|c| c.set(nasmc));
    specs.retain(|a| {
        !["phiu=", "ku=", "gdu=", "umax="]
            .iter()
            .any(|k| a.starts_with(k))
    });
    if specs.is_empty() {
        specs = vec!["paper".into(), "default".into()];
    }
    println!("| candidate | scenario | RMS Δu_ref (m/s) | max Δu_ref (m/s) | steps Δu_ref>0.1 | RMS Δτ_X (N) | ×VRP-PI | RMS Δτ_N (N·m) | τ_X sat (%) | after 30 s (%) | IAE x+y (s) | p50 solve (µs) | mean iterations | fallbacks |");
    println!("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|");
    for (preset, key) in [
        ("paper-constant-current", "i"),
        ("paper-varying-current", "ii"),
    ] {
        // With a dump among the candidates, VRP-PI's run is dumped beside it (`PATH-pi-i.csv`, …).
        let pi_dump = specs
            .iter()
            .find_map(|s| s.split_once(",dump="))
            .map(|(_, b)| format!("{b}-pi-{key}.csv"));
        let (pi, _) = run_dump(preset, "vrp-pi", None, pi_dump.as_deref())?;
        let row = |name: &str, (m, its): &Measured| {
            println!(
                "| {name} | ({key}) | {:.4} | {:.3} | {:.2} % | {:.3} | {:.2} | {:.3} | {:.2} | {:.2} | {:.2} | {:.0} | {its:.2} | {} |",
                m.chatter_rms_du_ref,
                m.chatter_max_du_ref,
                100.0 * m.chatter_jumps_u_ref,
                m.chatter_rms_dtau_x,
                m.chatter_rms_dtau_x / pi.chatter_rms_dtau_x,
                m.chatter_rms_dtau_n,
                100.0 * m.sat_fraction_surge,
                100.0 * m.sat_fraction_surge_after_transient,
                m.iae(),
                m.solve_times.map_or(0.0, |t| t.p50),
                m.fallbacks
            )
        };
        row("VRP-PI", &(pi, 0.0));
        for spec in &specs {
            let (spec, dump) = match spec.split_once(",dump=") {
                Some((a, b)) => (a, Some(format!("{b}-{key}.csv"))),
                None => (spec.as_str(), None),
            };
            // `LABEL:keys` names a row; the keys name it otherwise.
            let (label, spec) = spec.split_once(':').unwrap_or((spec, spec));
            let s = parse(spec)?;
            row(
                label,
                &run_dump(preset, "lnmpc", Some(&s), dump.as_deref())?,
            );
        }
    }
    Ok(())
}
