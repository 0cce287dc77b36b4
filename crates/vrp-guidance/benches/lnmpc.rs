//! LNMPC solver benchmarks on the paper's closed loops, against the one-pass baseline measured in the
//! same run.
//!
//! # What is replayed
//! For each preset (`paper-constant-current`, `paper-varying-current`: circle R = 30 m, 370 s, 3700
//! guidance steps with the far-from-path transient and the near-path regime) and each formulation
//! (`smooth`, the presets' default, and `paper`, Eq. 39 exactly), the closed loop (LNMPC + AEKF +
//! NASMC) is run once with that formulation and every guidance step's OCP is recorded: the state
//! `χ̂ = [x_e, y_e, ψ_e]` and `ψ̇_d` along the horizon (computed from the recorded ζ by
//! [`LnmpcGuidance::psid_along_horizon`], as the law does). The sequence is then replayed in order, so
//! a warm start sees what it sees in the loop, and each step gets the solver's own previous first
//! input as [`OcpProblem::prev_inputs`] (the smooth formulation's input-rate term reaches back to it),
//! as `LnmpcGuidance` feeds its applied command back.
//!
//! Modes: `converged-warm` (converged, from the shifted previous solution: the default law),
//! `rti-warm` (`rti_iterations` iterations from the shifted previous solution), `converged-cold`
//! (converged, from the auxiliary-law rollout every step).
//!
//! # What is printed
//! 1. Per (preset, formulation): the baseline, one objective + gradient evaluation
//!    (`Objective::cost_grad`: a forward RK4 rollout with sensitivities and the adjoint sweep) at the
//!    auxiliary-law rollout of a transient state, timed right before each mode's replay (median over
//!    batches), and one cost-only pass (`Objective::cost`, what a line-search trial costs).
//! 2. A per-step harness (criterion gives sample means, not per-step quantiles): every step is timed
//!    and the line gives median / p90 / p99 / max in µs **and in baseline passes** (µs divided by the
//!    baseline of that row), the mean, mean iterations, mean gradient evaluations and the statuses.
//! 3. Criterion benches of the baseline pass, the cost-only pass and `psid_along_horizon` (per
//!    guidance step, outside the solver) for the default (smooth) formulation.
//!
//! # Run
//! ```text
//! nice cargo bench -p vrp-guidance --bench lnmpc              # everything, ≈ 25 s on a quiet machine
//! nice cargo bench -p vrp-guidance --bench lnmpc -- --quick   # short criterion phase, ≈ 12 s
//! ```
//! Environment: `LNMPC_BENCH_FILTER="varying smooth"` runs only the replays whose label
//! (`preset formulation mode`) contains every word; `LNMPC_BENCH_CRITERION=0` skips the criterion phase;
//! `LNMPC_BENCH_CSV=path` also writes the per-step table as CSV. To compare two versions, build both
//! (`cargo bench --no-run` prints the binary), run the binaries back to back with `--bench`, and
//! compare the medians in baseline passes as well as in µs: a cheaper pass lowers the baseline too.

use criterion::Criterion;
use std::hint::black_box;
use std::io::Write;
use std::time::{Duration, Instant};
use vrp_guidance::guidance::{GuidanceContext, LnmpcGuidance, LnmpcProblemData};
use vrp_guidance::scenario::Scenario;
use vrp_guidance::sim::Sample;
use vrp_guidance::solver::ocp::Objective;
use vrp_guidance::solver::{
    Formulation, InitialGuess, LnmpcSettings, LnmpcSolver, OcpParams, OcpProblem, SolverMode,
    SolverStatus,
};

const PRESETS: [&str; 2] = ["paper-constant-current", "paper-varying-current"];

/// One recorded closed loop: the OCP of every guidance step.
struct Replay {
    preset: &'static str,
    formulation: Formulation,
    /// The preset's LNMPC settings with `formulation` set (mode, budget set per replay).
    settings: LnmpcSettings,
    /// Each step's parameters (U_d is the drift frame's W with the drift prediction).
    params: Vec<OcpParams>,
    states: Vec<[f64; 3]>,
    /// `ψ̇_d` along the horizon, N per step, flattened.
    psid: Vec<f64>,
}

impl Replay {
    fn n(&self) -> usize {
        self.settings.horizon_steps
    }

    fn psid(&self, k: usize) -> &[f64] {
        &self.psid[k * self.n()..(k + 1) * self.n()]
    }

    fn formulation_name(&self) -> &'static str {
        match self.formulation {
            Formulation::Smooth => "smooth",
            Formulation::Paper => "paper",
        }
    }
}

fn record(preset: &'static str, formulation: Formulation) -> Replay {
    let mut scn = Scenario::preset(preset).unwrap();
    assert_eq!(scn.guidance.law, "lnmpc", "{preset}: the preset's law");
    scn.guidance.lnmpc.formulation = formulation;
    let settings = scn.lnmpc_settings().unwrap();
    let (path, _) = scn.path.build().unwrap();
    let mut sim = scn.build().unwrap();
    let mut states = Vec::new();
    let mut psid = Vec::new();
    let mut params = Vec::new();
    let mut rec = |s: &Sample| {
        // The problem the law itself builds (in the drift frame with the default settings).
        let ctx = s.guidance_context(path.as_ref(), scn.reference, scn.input_box, settings.dt);
        let p = LnmpcProblemData::new(&settings, scn.guidance.lyapunov, &ctx);
        states.push(p.chi0);
        params.push(p.params);
        psid.extend_from_slice(&p.psid);
    };
    sim.run_for(scn.duration, &mut rec).unwrap();
    Replay {
        preset,
        formulation,
        settings,
        params,
        states,
        psid,
    }
}

#[derive(Clone, Copy, PartialEq)]
enum Mode {
    ConvergedWarm,
    RtiWarm,
    ConvergedCold,
}

impl Mode {
    const ALL: [Mode; 3] = [Mode::ConvergedWarm, Mode::RtiWarm, Mode::ConvergedCold];

    fn name(self) -> &'static str {
        match self {
            Mode::ConvergedWarm => "converged-warm",
            Mode::RtiWarm => "rti-warm",
            Mode::ConvergedCold => "converged-cold",
        }
    }

    fn solver_mode(self) -> SolverMode {
        match self {
            Mode::RtiWarm => SolverMode::Rti,
            _ => SolverMode::Converged,
        }
    }

    fn guess(self) -> InitialGuess<'static> {
        match self {
            Mode::ConvergedCold => InitialGuess::Auxiliary,
            _ => InitialGuess::Shifted,
        }
    }
}

fn solver_settings(tr: &Replay, mode: Mode) -> LnmpcSettings {
    LnmpcSettings {
        mode: mode.solver_mode(),
        time_budget_us: None,
        ..tr.settings.clone()
    }
}

/// The baseline's inputs: the auxiliary-law rollout of a transient state (step 100), with the
/// first of them as the applied input before it.
fn baseline_point(tr: &Replay) -> (Vec<f64>, [f64; 2]) {
    let k = 100.min(tr.states.len() - 1);
    let mut solver = LnmpcSolver::new(solver_settings(tr, Mode::RtiWarm)).unwrap();
    let prob = OcpProblem {
        chi0: tr.states[k],
        psid_dot: tr.psid(k),
        params: tr.params[k],
        prev_inputs: &[],
    };
    solver.solve(&prob, InitialGuess::Auxiliary).unwrap();
    let u: Vec<f64> = solver.inputs().iter().flat_map(|v| [v[0], v[1]]).collect();
    (u, solver.inputs()[0])
}

/// Median time (µs) of one `cost_grad` and of one `cost` pass, over batches.
fn baseline_us(tr: &Replay) -> (f64, f64) {
    let n = tr.n();
    let obj = Objective::new(&tr.settings);
    let (u, prev) = baseline_point(tr);
    let prev = [prev];
    let k = 100.min(tr.states.len() - 1);
    let prob = OcpProblem {
        chi0: tr.states[k],
        psid_dot: tr.psid(k),
        params: tr.params[k],
        prev_inputs: &prev,
    };
    let mut st = vec![[0.0; 3]; n + 1];
    let mut se = vec![[0.0; 15]; n];
    let mut gr = vec![0.0; 2 * n];
    let (batches, per) = (41, 100);
    let time = |f: &mut dyn FnMut()| {
        let mut t = Vec::with_capacity(batches);
        for _ in 0..batches {
            let t0 = Instant::now();
            for _ in 0..per {
                f();
            }
            t.push(t0.elapsed().as_secs_f64() * 1e6 / per as f64);
        }
        quantile(&mut t, 0.5)
    };
    let grad = time(&mut || {
        black_box(obj.cost_grad(black_box(&u), &prob, &mut st, &mut se, &mut gr));
    });
    let cost = time(&mut || {
        black_box(obj.cost(black_box(&u), &prob, &mut st));
    });
    (grad, cost)
}

fn quantile(v: &mut [f64], q: f64) -> f64 {
    v.sort_by(|a, b| a.partial_cmp(b).unwrap());
    let i = ((v.len() - 1) as f64 * q).round() as usize;
    v[i]
}

/// One replay of a recorded loop in one mode.
struct Row {
    label: String,
    baseline_us: f64,
    cost_pass_us: f64,
    steps: usize,
    /// median, p90, p99, max, mean (µs).
    q: [f64; 5],
    mean_iterations: f64,
    mean_gradient_evaluations: f64,
    /// converged, max-iterations, time-out, numerical-failure.
    statuses: [usize; 4],
}

fn replay(tr: &Replay, mode: Mode, label: String) -> Row {
    let (baseline_us, cost_pass_us) = baseline_us(tr);
    let mut solver = LnmpcSolver::new(solver_settings(tr, mode)).unwrap();
    let mut times = Vec::with_capacity(tr.states.len());
    let (mut iters, mut evals) = (0u64, 0u64);
    let mut statuses = [0usize; 4];
    let mut prev: Option<[f64; 2]> = None;
    for (k, chi0) in tr.states.iter().enumerate() {
        let prev_inputs = prev.as_slice();
        let prob = OcpProblem {
            chi0: *chi0,
            psid_dot: tr.psid(k),
            params: tr.params[k],
            prev_inputs,
        };
        let t0 = Instant::now();
        let out = solver.solve(&prob, mode.guess()).unwrap();
        times.push(t0.elapsed().as_secs_f64() * 1e6);
        iters += out.iterations as u64;
        evals += out.gradient_evaluations as u64;
        statuses[out.status.code() as usize] += 1;
        // What the law applies: the first input, or the auxiliary law on a failed solve.
        prev = Some(if out.status == SolverStatus::NumericalFailure {
            let p = &tr.params[k];
            let (u, r) = p
                .gains
                .clipped(chi0[0], chi0[1], chi0[2], p.ud, p.ex, &p.input_box);
            [u, r]
        } else {
            out.first_input
        });
    }
    let m = times.len();
    let mean = times.iter().sum::<f64>() / m as f64;
    let q = [
        quantile(&mut times, 0.5),
        quantile(&mut times, 0.9),
        quantile(&mut times, 0.99),
        quantile(&mut times, 1.0),
        mean,
    ];
    Row {
        label,
        baseline_us,
        cost_pass_us,
        steps: m,
        q,
        mean_iterations: iters as f64 / m as f64,
        mean_gradient_evaluations: evals as f64 / m as f64,
        statuses,
    }
}

fn print_row(r: &Row) {
    let p = |v: f64| v / r.baseline_us;
    println!(
        "per-step {:<45} baseline {:5.2} µs (cost-only {:5.2})  median {:7.1} µs {:5.1} passes  p90 {:7.1} µs {:5.1}  p99 {:7.1} µs {:6.1}  max {:7.1} µs {:6.1}  mean {:7.1} µs  iterations {:5.2}  grad evals {:5.2}  statuses conv {} max-it {} time-out {} fail {}",
        r.label,
        r.baseline_us,
        r.cost_pass_us,
        r.q[0],
        p(r.q[0]),
        r.q[1],
        p(r.q[1]),
        r.q[2],
        p(r.q[2]),
        r.q[3],
        p(r.q[3]),
        r.q[4],
        r.mean_iterations,
        r.mean_gradient_evaluations,
        r.statuses[0],
        r.statuses[1],
        r.statuses[2],
        r.statuses[3],
    );
}

fn write_csv(path: &str, rows: &[Row]) -> std::io::Result<()> {
    let mut f = std::fs::File::create(path)?;
    writeln!(
        f,
        "preset,formulation,mode,steps,baseline_us,cost_pass_us,median_us,p90_us,p99_us,max_us,mean_us,median_passes,p99_passes,mean_iterations,mean_gradient_evaluations,converged,max_iterations,time_out,numerical_failure"
    )?;
    for r in rows {
        let parts: Vec<&str> = r.label.split_whitespace().collect();
        writeln!(
            f,
            "{},{},{},{},{:.4},{:.4},{:.3},{:.3},{:.3},{:.3},{:.3},{:.3},{:.3},{:.4},{:.4},{},{},{},{}",
            parts[0],
            parts[1],
            parts[2],
            r.steps,
            r.baseline_us,
            r.cost_pass_us,
            r.q[0],
            r.q[1],
            r.q[2],
            r.q[3],
            r.q[4],
            r.q[0] / r.baseline_us,
            r.q[2] / r.baseline_us,
            r.mean_iterations,
            r.mean_gradient_evaluations,
            r.statuses[0],
            r.statuses[1],
            r.statuses[2],
            r.statuses[3]
        )?;
    }
    Ok(())
}

fn selected(label: &str, filter: &str) -> bool {
    filter.split_whitespace().all(|w| label.contains(w))
}

fn criterion_benches(c: &mut Criterion, tr: &Replay) {
    let n = tr.n();
    let mut g = c.benchmark_group("lnmpc");
    g.warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(3));
    let obj = Objective::new(&tr.settings);
    let (u, prev) = baseline_point(tr);
    let prev = [prev];
    let k = 100.min(tr.states.len() - 1);
    let prob = OcpProblem {
        chi0: tr.states[k],
        psid_dot: tr.psid(k),
        params: tr.params[k],
        prev_inputs: &prev,
    };
    let mut st = vec![[0.0; 3]; n + 1];
    let mut se = vec![[0.0; 15]; n];
    let mut gr = vec![0.0; 2 * n];
    g.bench_function("baseline_cost_gradient_pass", |b| {
        b.iter(|| black_box(obj.cost_grad(black_box(&u), &prob, &mut st, &mut se, &mut gr)))
    });
    g.bench_function("cost_pass", |b| {
        b.iter(|| black_box(obj.cost(black_box(&u), &prob, &mut st)))
    });
    // ψ̇_d along the horizon, once per guidance step, outside the solver.
    let scn = Scenario::preset(tr.preset).unwrap();
    let (path, _) = scn.path.build().unwrap();
    let zeta = 0.3;
    let ctx = GuidanceContext {
        t: 0.0,
        dt: tr.settings.dt,
        eta: [0.0; 3],
        nu: [0.0; 3],
        path: path.as_ref(),
        zeta,
        point: path.eval(zeta),
        reference: scn.reference,
        beta_hat: 0.0,
        errors: Default::default(),
        input_box: scn.input_box,
    };
    let mut w = vec![0.0; n];
    g.bench_function("psid_along_horizon", |b| {
        b.iter(|| {
            LnmpcGuidance::psid_along_horizon(black_box(&ctx), tr.settings.dt, &mut w);
            black_box(w[n - 1])
        })
    });
    g.finish();
}

fn main() {
    let filter = std::env::var("LNMPC_BENCH_FILTER").unwrap_or_default();
    let mut rows = Vec::new();
    let mut default_replay = None;
    for preset in PRESETS {
        for formulation in [Formulation::Smooth, Formulation::Paper] {
            let wanted: Vec<Mode> = Mode::ALL
                .into_iter()
                .filter(|m| {
                    let f = match formulation {
                        Formulation::Smooth => "smooth",
                        Formulation::Paper => "paper",
                    };
                    selected(&format!("{preset} {f} {}", m.name()), &filter)
                })
                .collect();
            if wanted.is_empty() {
                continue;
            }
            let t0 = Instant::now();
            let tr = record(preset, formulation);
            eprintln!(
                "recorded {preset} ({}): {} steps in {:.1} s",
                tr.formulation_name(),
                tr.states.len(),
                t0.elapsed().as_secs_f64()
            );
            for mode in wanted {
                let label = format!("{preset} {} {}", tr.formulation_name(), mode.name());
                let row = replay(&tr, mode, label);
                print_row(&row);
                rows.push(row);
            }
            if formulation == Formulation::Smooth && default_replay.is_none() {
                default_replay = Some(tr);
            }
        }
    }
    if let Ok(path) = std::env::var("LNMPC_BENCH_CSV") {
        write_csv(&path, &rows).unwrap();
        eprintln!("wrote {path}");
    }
    let criterion_on = std::env::var("LNMPC_BENCH_CRITERION").map_or(true, |v| v != "0");
    if let (true, Some(tr)) = (criterion_on, default_replay) {
        let mut c = Criterion::default().configure_from_args();
        criterion_benches(&mut c, &tr);
        c.final_summary();
    }
}
