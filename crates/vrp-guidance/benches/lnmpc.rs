//! LNMPC solver benchmarks on the paper's closed loop.
//!
//! The sequence of OCPs is recorded once from a full closed-loop run of the `paper-constant-current`
//! preset (LNMPC + AEKF + NASMC, 370 s, 3700 guidance steps: the far-from-path transient and the
//! near-path regime), then replayed in order so a warm start sees what it sees in the loop.
//!
//! 1. A per-step harness (criterion gives sample means, not per-step quantiles) times every step and
//!    prints median / p90 / p99 / max for `converged` warm, `rti` warm and `converged` cold.
//! 2. Criterion benches of one step of each mode (cycling through the sequence) and, as the baseline
//!    measured in the same run, one objective + gradient evaluation (forward RK4 + adjoint pass).
//!
//! Run: `cargo bench -p vrp-guidance --bench lnmpc`

use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;
use std::time::Instant;
use vrp_guidance::scenario::Scenario;
use vrp_guidance::sim::Sample;
use vrp_guidance::solver::ocp::Objective;
use vrp_guidance::solver::{
    InitialGuess, LnmpcSettings, LnmpcSolver, OcpParams, OcpProblem, SolverMode, SolverStatus,
};

struct Trajectory {
    states: Vec<[f64; 3]>,
    psid: Vec<f64>,
    params: OcpParams,
}

fn record() -> Trajectory {
    let scn = Scenario::preset("paper-constant-current").unwrap();
    let mut sim = scn.build().unwrap();
    let mut states = Vec::new();
    let mut psid = Vec::new();
    let mut rec = |s: &Sample| {
        states.push([s.errors.x_e, s.errors.y_e, s.errors.psi_e]);
        // On the circle γ̇_d = κ U_d is constant along the horizon.
        psid.push(s.errors.gamma_d_rate);
    };
    sim.run_for(scn.duration, &mut rec).unwrap();
    let params = OcpParams {
        ud: scn.reference.ud,
        ex: scn.reference.ex,
        input_box: scn.input_box,
        gains: scn.guidance.lyapunov,
    };
    Trajectory {
        states,
        psid,
        params,
    }
}

fn settings(mode: SolverMode) -> LnmpcSettings {
    LnmpcSettings {
        mode,
        time_budget_us: None,
        ..LnmpcSettings::paper() // the problem BENCHMARKS.md times: Eq. (39)
    }
}

fn quantile(v: &mut [f64], q: f64) -> f64 {
    v.sort_by(|a, b| a.partial_cmp(b).unwrap());
    let i = ((v.len() - 1) as f64 * q).round() as usize;
    v[i]
}

fn per_step_harness(tr: &Trajectory) {
    let n = LnmpcSettings::default().horizon_steps;
    for (label, mode, warm) in [
        ("converged, warm", SolverMode::Converged, true),
        ("rti, warm", SolverMode::Rti, true),
        ("converged, cold", SolverMode::Converged, false),
    ] {
        let mut solver = LnmpcSolver::new(settings(mode)).unwrap();
        let mut times = Vec::with_capacity(tr.states.len());
        let mut iters = 0u64;
        let mut not_conv = 0;
        let mut psid = vec![0.0; n];
        for (k, chi0) in tr.states.iter().enumerate() {
            psid.iter_mut().for_each(|w| *w = tr.psid[k]);
            let prob = OcpProblem {
                chi0: *chi0,
                psid_dot: &psid,
                params: tr.params,
                prev_inputs: &[],
            };
            let g = if warm {
                InitialGuess::Shifted
            } else {
                InitialGuess::Auxiliary
            };
            let t0 = Instant::now();
            let out = solver.solve(&prob, g).unwrap();
            times.push(t0.elapsed().as_secs_f64() * 1e6);
            iters += out.iterations as u64;
            if mode == SolverMode::Converged && out.status != SolverStatus::Converged {
                not_conv += 1;
            }
        }
        let m = times.len();
        let mean = times.iter().sum::<f64>() / m as f64;
        let (p50, p90, p99, max) = (
            quantile(&mut times, 0.5),
            quantile(&mut times, 0.9),
            quantile(&mut times, 0.99),
            quantile(&mut times, 1.0),
        );
        println!(
            "per-step {label:<16} steps {m}  median {p50:8.1} µs  p90 {p90:8.1}  p99 {p99:8.1}  max {max:8.1}  mean {mean:8.1}  mean iterations {:.1}  not converged {not_conv}",
            iters as f64 / m as f64
        );
    }
}

fn benches(c: &mut Criterion) {
    let tr = record();
    per_step_harness(&tr);
    let n = LnmpcSettings::default().horizon_steps;
    let mut g = c.benchmark_group("lnmpc");
    for (label, mode, warm) in [
        ("converged_warm_step", SolverMode::Converged, true),
        ("rti_warm_step", SolverMode::Rti, true),
        ("converged_cold_step", SolverMode::Converged, false),
    ] {
        let mut solver = LnmpcSolver::new(settings(mode)).unwrap();
        let mut k = 0usize;
        let mut psid = vec![0.0; n];
        g.bench_function(label, |b| {
            b.iter(|| {
                let i = k % tr.states.len();
                k += 1;
                psid.iter_mut().for_each(|w| *w = tr.psid[i]);
                let prob = OcpProblem {
                    chi0: tr.states[i],
                    psid_dot: &psid,
                    params: tr.params,
                    prev_inputs: &[],
                };
                let guess = if warm {
                    InitialGuess::Shifted
                } else {
                    InitialGuess::Auxiliary
                };
                black_box(solver.solve(&prob, guess).unwrap())
            })
        });
    }
    // Baseline: one forward + adjoint pass at the auxiliary-law rollout of a mid-transient state.
    let s = LnmpcSettings::paper();
    let obj = Objective::new(&s);
    let psid = vec![tr.psid[0]; n];
    let prob = OcpProblem {
        chi0: tr.states[100],
        psid_dot: &psid,
        params: tr.params,
        prev_inputs: &[],
    };
    let mut solver = LnmpcSolver::new(settings(SolverMode::Rti)).unwrap();
    solver.solve(&prob, InitialGuess::Auxiliary).unwrap();
    let u: Vec<f64> = solver.inputs().iter().flat_map(|v| [v[0], v[1]]).collect();
    let mut st = vec![[0.0; 3]; n + 1];
    let mut se = vec![[0.0; 15]; n];
    let mut gr = vec![0.0; 2 * n];
    g.bench_function("baseline_cost_gradient_pass", |b| {
        b.iter(|| black_box(obj.cost_grad(black_box(&u), &prob, &mut st, &mut se, &mut gr)))
    });
    g.finish();
}

criterion_group!(lnmpc, benches);
criterion_main!(lnmpc);
