//! Replay the OCPs of the LNMPC's closed loop, step by step, and report what each solve cost — in
//! wall time and, noise-free, in passes over the horizon ([`SolveWork`]) — with the statuses, the
//! Gauss–Newton cut-backs and L-BFGS fallbacks, and where in the run the slow steps are. The
//! measurements behind `docs/solver.md`, "Iterations per step".
//!
//! ```sh
//! cargo run --release -p vrp-guidance --example lnmpc_replay
//! cargo run --release -p vrp-guidance --example lnmpc_replay -- default mode=rti 'mode=rti,rti=2'
//! cargo run --release -p vrp-guidance --example lnmpc_replay -- --slowest 20 default
//! cargo run --release -p vrp-guidance --example lnmpc_replay -- --record-paper default
//! cargo run --release -p vrp-guidance --example lnmpc_replay -- --closed-loop default mode=rti
//! ```
//!
//! The problems are recorded once per preset (`paper-constant-current`, `paper-varying-current`)
//! from a closed-loop run with the preset's own `[guidance.lnmpc]` (the smooth formulation; with
//! `--record-paper` the paper's formulation, Eq. 39, which `vrpg reproduce` runs beside it): at
//! every guidance step the problem as the law builds it (`LnmpcProblemData`: χ̂, the parameters and
//! ψ̇_d along the horizon, in the drift frame with the default settings, from the scenario's
//! `Scenario::lnmpc_settings`) and the input applied one step before. The replay with the
//! recording's settings must give back the applied commands (checked, printed as `replay
//! mismatch`; above 1e-9 it is an error), so the replay sees what the closed loop saw. Each
//! candidate (a comma-separated list of keys applied to the preset's settings: `paper`,
//! `mode=rti`, `rti=N`, `tol=X`, `maxit=N`, `budget=US`, `cold`) is then replayed warm, in order,
//! and compared with a tight reference solve (tol 1e-10) of each problem: `max |Δv₀|` is the
//! largest difference of the first input.
//!
//! `--closed-loop` runs each candidate in closed loop instead (both presets) and prints tracking,
//! the chatter index and effort. `--trace T` prints the iterations of the step at time T.
//!
//! Timings are medians of one run on a shared machine: compare them only with the baseline pass
//! (one objective + gradient evaluation) printed by the same run.

use std::error::Error;
use std::time::Instant;
use vrp_guidance::guidance::LnmpcProblemData;
use vrp_guidance::scenario::Scenario;
use vrp_guidance::sim::Sample;
use vrp_guidance::solver::ocp::Objective;
use vrp_guidance::solver::{
    Formulation, InitialGuess, LnmpcSettings, LnmpcSolver, OcpProblem, SolveOutcome, SolverMode,
};

/// One recorded OCP.
struct Step {
    t: f64,
    /// χ̂, the parameters (U_d is the drift frame's W with the drift prediction), ψ̇_d.
    problem: LnmpcProblemData,
    prev: Option<[f64; 2]>,
    applied: [f64; 2],
}

struct Recording {
    preset: &'static str,
    settings: LnmpcSettings,
    steps: Vec<Step>,
}

fn record(preset: &'static str, paper: bool) -> Result<Recording, Box<dyn Error>> {
    let mut scn = Scenario::preset(preset)?;
    if paper {
        scn.guidance.lnmpc.formulation = Formulation::Paper;
    }
    let settings = scn.lnmpc_settings()?;
    let (path, _) = scn.path.build()?;
    let mut sim = scn.build()?;
    let mut steps: Vec<Step> = Vec::new();
    let mut rec = |s: &Sample| {
        // The problem the law itself builds (in the drift frame with the default settings).
        let ctx = s.guidance_context(path.as_ref(), scn.reference, scn.input_box, settings.dt);
        let p = LnmpcProblemData::new(&settings, scn.guidance.lyapunov, &ctx);
        steps.push(Step {
            t: s.t,
            problem: p,
            prev: steps.last().map(|p: &Step| p.applied),
            applied: [s.command.u_ref, s.command.r_ref],
        });
    };
    sim.run_for(scn.duration, &mut rec)?;
    Ok(Recording {
        preset,
        settings,
        steps,
    })
}

fn parse(spec: &str, base: &LnmpcSettings) -> Result<(LnmpcSettings, bool), Box<dyn Error>> {
    let mut s = base.clone();
    let mut cold = false;
    for kv in spec.split(',').filter(|x| !x.is_empty()) {
        let (k, v) = kv.split_once('=').unwrap_or((kv, ""));
        let num = || v.parse::<f64>();
        match k {
            "default" => {}
            "paper" => s.formulation = Formulation::Paper,
            "mode" => {
                s.mode = match v {
                    "rti" => SolverMode::Rti,
                    "converged" => SolverMode::Converged,
                    _ => return Err(format!("mode={v}: rti or converged").into()),
                }
            }
            "rti" => s.rti_iterations = num()? as u32,
            "tol" => s.tolerance = num()?,
            "maxit" => s.max_iterations = num()? as u32,
            "budget" => s.time_budget_us = Some(num()?),
            "cold" => cold = true,
            _ => return Err(format!("unknown key '{k}'").into()),
        }
    }
    Ok((s, cold))
}

fn problem<'a>(st: &'a Step, prev: &'a [[f64; 2]]) -> OcpProblem<'a> {
    st.problem.problem(prev)
}

fn quantile(v: &[f64], q: f64) -> f64 {
    let mut v = v.to_vec();
    v.sort_by(|a, b| a.total_cmp(b));
    v[((v.len() - 1) as f64 * q).round() as usize]
}

/// The times of one objective + gradient pass and of one objective-only pass (medians of 2000) at
/// the problem of step `k`.
fn baseline_pass_us(rec: &Recording, settings: &LnmpcSettings, k: usize) -> (f64, f64) {
    let obj = Objective::new(settings);
    let n = settings.horizon_steps;
    let st = &rec.steps[k];
    let prev: Vec<[f64; 2]> = st.prev.into_iter().collect();
    let prob = problem(st, &prev);
    let u: Vec<f64> = (0..n).flat_map(|_| st.applied).collect();
    let (mut x, mut se, mut g) = (vec![[0.0; 3]; n + 1], vec![[0.0; 15]; n], vec![0.0; 2 * n]);
    let mut t = Vec::with_capacity(2000);
    for _ in 0..2000 {
        let t0 = Instant::now();
        std::hint::black_box(obj.cost_grad(
            std::hint::black_box(&u),
            &prob,
            &mut x,
            &mut se,
            &mut g,
        ));
        t.push(t0.elapsed().as_secs_f64() * 1e6);
    }
    let mut tc = Vec::with_capacity(2000);
    for _ in 0..2000 {
        let t0 = Instant::now();
        std::hint::black_box(obj.cost(std::hint::black_box(&u), &prob, &mut x));
        tc.push(t0.elapsed().as_secs_f64() * 1e6);
    }
    (quantile(&t, 0.5), quantile(&tc, 0.5))
}

/// Least-squares fit of the step times to `a·gradient + b·cost + c·gn passes` (µs each): the cost
/// of a Riccati recursion is not timed on its own (it is private), this estimates it.
fn fit_pass_costs(r: &Replay) -> [f64; 3] {
    let mut ata = [[0.0; 3]; 3];
    let mut atb = [0.0; 3];
    for (o, t) in r.outcomes.iter().zip(&r.times) {
        let x = [
            o.work.gradient_passes as f64,
            o.work.cost_passes as f64,
            o.work.gn_directions as f64,
        ];
        for i in 0..3 {
            atb[i] += x[i] * t;
            for j in 0..3 {
                ata[i][j] += x[i] * x[j];
            }
        }
    }
    let m = nalgebra::Matrix3::from_fn(|i, j| ata[i][j]);
    let b = nalgebra::Vector3::from_column_slice(&atb);
    let c = m.lu().solve(&b).unwrap_or_default();
    [c[0], c[1], c[2]]
}

struct Replay {
    outcomes: Vec<SolveOutcome>,
    times: Vec<f64>,
    first: Vec<[f64; 2]>,
}

fn replay(rec: &Recording, settings: &LnmpcSettings, cold: bool) -> Replay {
    let mut solver = LnmpcSolver::new(settings.clone()).expect("valid settings");
    let mut r = Replay {
        outcomes: Vec::new(),
        times: Vec::new(),
        first: Vec::new(),
    };
    for st in &rec.steps {
        let prev: Vec<[f64; 2]> = st.prev.into_iter().collect();
        let prob = problem(st, &prev);
        let guess = if cold {
            InitialGuess::Auxiliary
        } else {
            InitialGuess::Shifted
        };
        let t0 = Instant::now();
        let out = solver
            .solve(&prob, guess)
            .expect("recorded problems are valid");
        r.times.push(t0.elapsed().as_secs_f64() * 1e6);
        r.first.push(out.first_input);
        r.outcomes.push(out);
    }
    r
}

/// The residual, cost and first input after 0, 1, 2, … iterations of the step nearest `t`, from
/// the warm start the closed loop gives it (the shifted solution of the step before).
fn trace_step(rec: &Recording, t: f64) {
    let k = rec
        .steps
        .iter()
        .position(|s| s.t >= t - 1e-9)
        .unwrap_or(rec.steps.len() - 1)
        .max(1);
    let mut solver = LnmpcSolver::new(rec.settings.clone()).expect("valid");
    for st in &rec.steps[..k] {
        let prev: Vec<[f64; 2]> = st.prev.into_iter().collect();
        solver
            .solve(&problem(st, &prev), InitialGuess::Shifted)
            .expect("valid");
    }
    let n = rec.settings.horizon_steps;
    let shifted: Vec<[f64; 2]> = (0..n)
        .map(|j| solver.inputs()[(j + 1).min(n - 1)])
        .collect();
    let st = &rec.steps[k];
    let prev: Vec<[f64; 2]> = st.prev.into_iter().collect();
    println!(
        "  trace of the step at t = {:.1} s, χ̂ = {:?}:",
        st.t, st.problem.chi0
    );
    for it in 1..=12u32 {
        let mut s = LnmpcSolver::new(LnmpcSettings {
            max_iterations: it,
            ..rec.settings.clone()
        })
        .expect("valid");
        let o = s
            .solve(&problem(st, &prev), InitialGuess::Given(&shifted))
            .expect("valid");
        println!(
            "    max_iterations {it:2}: {} after {} | residual {:.2e} | cost {:.10} | v₀ [{:.6}, {:.6}] | work {:?}",
            o.status.as_str(),
            o.iterations,
            o.residual,
            o.cost,
            o.first_input[0],
            o.first_input[1],
            o.work
        );
        if o.status == vrp_guidance::solver::SolverStatus::Converged {
            break;
        }
    }
}

/// Closed-loop runs of both presets per candidate: tracking (IAE), the chatter index and effort
/// (`metrics` module), solver work per step.
fn closed_loop_table(specs: &[String]) -> Result<(), Box<dyn Error>> {
    use vrp_guidance::metrics::{MetricsSettings, RunMetrics};
    use vrp_guidance::sim::MemoryRecorder;
    println!("| candidate | scenario | IAE x+y (s) | RMS Δu_ref (m/s) | max Δu_ref (m/s) | RMS Δr_ref (rad/s) | RMS Δτ_X (N) | RMS Δτ_N (N·m) | τ_X sat (%) | ∫τ_X² (N²s) | p50 solve (µs) | mean iterations | fallbacks |");
    println!("|---|---|---|---|---|---|---|---|---|---|---|---|---|");
    for (preset, key) in [
        ("paper-constant-current", "i"),
        ("paper-varying-current", "ii"),
    ] {
        for spec in specs {
            let mut sc = Scenario::preset(preset)?;
            let (s, cold) = parse(spec, &sc.guidance.lnmpc)?;
            sc.guidance.lnmpc = LnmpcSettings {
                warm_start: !cold,
                ..s
            };
            let mut sim = sc.build()?;
            let mut rec = MemoryRecorder::default();
            sim.run_for(sc.duration, &mut rec)?;
            if let Ok(dir) = std::env::var("LNMPC_REPLAY_DUMP") {
                use std::fmt::Write;
                let mut f = String::from("t,u_ref,r_ref,tau_x,tau_n,x_e,y_e,psi_e,clf_active\n");
                for x in &rec.samples {
                    writeln!(
                        f,
                        "{},{},{},{},{},{},{},{},{}",
                        x.t,
                        x.command.u_ref,
                        x.command.r_ref,
                        x.tau.surge,
                        x.tau.yaw,
                        x.errors.x_e,
                        x.errors.y_e,
                        x.errors.psi_e,
                        x.guidance.clf_active.unwrap_or(false) as u8
                    )?;
                }
                std::fs::write(format!("{dir}/{spec}-{key}.csv"), f)?;
            }
            let m = RunMetrics::compute(&rec.samples, &MetricsSettings::default())?;
            let its: f64 = rec
                .samples
                .iter()
                .map(|x| x.guidance.iterations.unwrap_or(0) as f64)
                .sum::<f64>()
                / rec.samples.len() as f64;
            println!(
                "| {spec} | ({key}) | {:.2} | {:.4} | {:.3} | {:.4} | {:.3} | {:.3} | {:.2} | {:.3e} | {:.0} | {its:.2} | {} |",
                m.iae(),
                m.chatter_rms_du_ref,
                m.chatter_max_du_ref,
                m.chatter_rms_dr_ref,
                m.chatter_rms_dtau_x,
                m.chatter_rms_dtau_n,
                100.0 * m.sat_fraction_surge,
                m.effort_surge,
                m.solve_times.map_or(0.0, |t| t.p50),
                m.fallbacks
            );
        }
    }
    Ok(())
}

fn main() -> Result<(), Box<dyn Error>> {
    let mut args: Vec<String> = std::env::args().skip(1).collect();
    let mut slowest = 0usize;
    if let Some(i) = args.iter().position(|a| a == "--slowest") {
        slowest = args.get(i + 1).and_then(|v| v.parse().ok()).unwrap_or(20);
        args.drain(i..(i + 2).min(args.len()));
    }
    let mut trace: Vec<f64> = Vec::new();
    while let Some(i) = args.iter().position(|a| a == "--trace") {
        trace.push(
            args.get(i + 1)
                .and_then(|v| v.parse().ok())
                .unwrap_or(100.0),
        );
        args.drain(i..(i + 2).min(args.len()));
    }
    let record_paper = args.iter().any(|a| a == "--record-paper");
    args.retain(|a| a != "--record-paper");
    let closed_loop = args.iter().any(|a| a == "--closed-loop");
    args.retain(|a| a != "--closed-loop");
    if args.is_empty() {
        args = vec!["default".into(), "mode=rti".into()];
    }
    if closed_loop {
        return closed_loop_table(&args);
    }
    for preset in ["paper-constant-current", "paper-varying-current"] {
        let rec = record(preset, record_paper)?;
        // The replay with the recording's settings must reproduce the applied commands.
        let same = replay(&rec, &rec.settings, false);
        let mismatch = rec
            .steps
            .iter()
            .zip(&same.first)
            .map(|(s, f)| (s.applied[0] - f[0]).abs().max((s.applied[1] - f[1]).abs()))
            .fold(0.0f64, f64::max);
        if mismatch > 1e-9 {
            return Err(format!(
                "{preset}: the replay differs from the closed loop's commands by {mismatch:.1e}: it does not replay the law's problems"
            )
            .into());
        }
        let reference = {
            let tight = LnmpcSettings {
                tolerance: 1e-10,
                max_iterations: 20_000,
                ..rec.settings.clone()
            };
            replay(&rec, &tight, false).first
        };
        let (base, cost_pass) = baseline_pass_us(&rec, &rec.settings, rec.steps.len() / 2);
        let fit = fit_pass_costs(&same);
        println!(
            "\n{} ({} steps): baseline pass {base:.2} µs, cost-only pass {cost_pass:.2} µs; fit of the step times: gradient pass {:.2}, cost pass {:.2}, GN direction {:.2} µs; replay mismatch {mismatch:.1e}",
            rec.preset,
            rec.steps.len(), fit[0], fit[1], fit[2]
        );
        println!("| candidate | median µs | p90 | p99 | max | mean | median passes (grad+cost+gn) | mean passes | p99 passes | max passes | iterations mean/max | statuses c/mi/to/nf | GN cut-backs | L-BFGS steps | γ halvings | max \\|Δv₀\\| | time in steps > 300 µs |");
        println!("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|");
        for &tt in &trace {
            trace_step(&rec, tt);
        }
        for spec in &args {
            let (s, cold) = parse(spec, &rec.settings)?;
            let r = replay(&rec, &s, cold);
            let m = r.outcomes.len();
            if let Ok(dir) = std::env::var("LNMPC_REPLAY_DUMP") {
                use std::fmt::Write;
                let mut f = String::from("t,u0,r0,u0_ref,r0_ref\n");
                for ((st, v), w) in rec.steps.iter().zip(&r.first).zip(&reference) {
                    writeln!(f, "{},{},{},{},{}", st.t, v[0], v[1], w[0], w[1])?;
                }
                std::fs::write(format!("{dir}/replay-{spec}-{}.csv", rec.preset), f)?;
            }
            let passes: Vec<f64> = r
                .outcomes
                .iter()
                .map(|o| {
                    (o.work.gradient_passes + o.work.cost_passes + o.work.gn_directions) as f64
                })
                .collect();
            let mut stat = [0usize; 4];
            for o in &r.outcomes {
                stat[o.status.code() as usize] += 1;
            }
            let sum = |f: &dyn Fn(&SolveOutcome) -> u32| -> u64 {
                r.outcomes.iter().map(|o| f(o) as u64).sum()
            };
            let dv = reference
                .iter()
                .zip(&r.first)
                .map(|(a, b)| (a[0] - b[0]).abs().max((a[1] - b[1]).abs()))
                .fold(0.0f64, f64::max);
            let total: f64 = r.times.iter().sum();
            let slow: f64 = r.times.iter().filter(|t| **t > 300.0).sum();
            let n_slow = r.times.iter().filter(|t| **t > 300.0).count();
            let mean_it = sum(&|o| o.iterations) as f64 / m as f64;
            let max_it = r.outcomes.iter().map(|o| o.iterations).max().unwrap_or(0);
            let med = quantile(&r.times, 0.5);
            println!(
                "| {spec} | {med:.1} ({:.1} passes) | {:.1} | {:.1} | {:.0} | {:.1} | {:.0} | {:.2} | {:.0} | {:.0} | {mean_it:.2} / {max_it} | {}/{}/{}/{} | {} | {} | {} | {dv:.1e} | {:.1} % ({n_slow} steps) |",
                med / base,
                quantile(&r.times, 0.9),
                quantile(&r.times, 0.99),
                quantile(&r.times, 1.0),
                total / m as f64,
                quantile(&passes, 0.5),
                passes.iter().sum::<f64>() / m as f64,
                quantile(&passes, 0.99),
                quantile(&passes, 1.0),
                stat[0],
                stat[1],
                stat[2],
                stat[3],
                sum(&|o| o.work.gn_cutbacks),
                sum(&|o| o.work.lbfgs_directions),
                sum(&|o| o.work.step_halvings),
                100.0 * slow / total,
            );
            if slowest > 0 {
                let mut hist = [0usize; 12];
                for (o, st) in r.outcomes.iter().zip(&rec.steps) {
                    if st.t >= 30.0 {
                        hist[(o.iterations as usize).min(11)] += 1;
                    }
                }
                println!("  iterations per step after t = 30 s (0 … 10, ≥ 11): {hist:?}");
                if std::env::var("LNMPC_REPLAY_T").is_ok() {
                    for (o, st) in r.outcomes.iter().zip(&rec.steps) {
                        if st.t > 36.5 && st.t < 37.6 {
                            println!(
                                "    t {:.1} residual {:.3e} cost {:.6} v0 {:?}",
                                st.t, o.residual, o.cost, o.first_input
                            );
                        }
                    }
                }
                let mut idx: Vec<usize> = (0..m).collect();
                idx.sort_by(|a, b| passes[*b].total_cmp(&passes[*a]));
                println!("  slowest {slowest} by passes: t (s) | χ̂ | status | iterations | grad/cost/gn passes | GN cut-backs | L-BFGS | γ halvings | µs");
                for &k in idx.iter().take(slowest) {
                    let (o, st) = (&r.outcomes[k], &rec.steps[k]);
                    println!(
                        "  {:7.1} | [{:+.3}, {:+.3}, {:+.3}] | {} | {} | {}/{}/{} | {} | {} | {} | {:.0}",
                        st.t,
                        st.problem.chi0[0],
                        st.problem.chi0[1],
                        st.problem.chi0[2],
                        o.status.as_str(),
                        o.iterations,
                        o.work.gradient_passes,
                        o.work.cost_passes,
                        o.work.gn_directions,
                        o.work.gn_cutbacks,
                        o.work.lbfgs_directions,
                        o.work.step_halvings,
                        r.times[k]
                    );
                }
            }
        }
    }
    Ok(())
}
