//! The LNMPC solver far from the path, against CasADi/IPOPT: seeded states with x_e, y_e ∈ [−10, 10] m
//! and ψ_e ∈ [−π/2, π/2], both cost forms of Eq. (39), clf = first, each solved from the solver's cold start
//! exactly as `vrpg ocp` does (default settings: tolerance 1e-6, 500 iterations). The reference is the
//! committed fixtures `fixtures/lnmpc_ipopt_far.json` (`scripts/reference/ocp_ipopt.py --far 1000`, seed
//! 11) and `fixtures/lnmpc_ipopt_far_holdout.json` (`--far 1000 --seed 12`): multiple shooting, exact
//! Hessian, tol 1e-10, three starts per state, the best cost kept — an independent solver of the same
//! problem written again from the paper. The cold start's rule (more starts only where the auxiliary
//! start's solution stops) was read off the seed-11 states; the seed-12 ones were made after it was
//! fixed (a hold-out).
//!
//! What must hold (issue 11): the cold start (`InitialGuess::Cold`, several starts where that solution
//! stops) is never worse than the auxiliary-law start alone, and is that start's solve where it tries no
//! other; no solve ends at the iteration limit; every solution is stationary by the
//! KKT residual (`LnmpcSolver::kkt_residual`, which a saturated corner cannot fake: it projects the
//! gradient on the tangent cone, independent of the step size); the cost is within 1e-6 (relative) of
//! IPOPT's best on at least 99 % of the states; and where the costs agree, so do the first inputs (1e-4).

use vrp_guidance::solver::{
    CostForm, InitialGuess, LnmpcSettings, LnmpcSolver, OcpParams, OcpProblem, SolverStatus,
};

fn f(v: &serde_json::Value) -> f64 {
    v.as_f64().unwrap()
}

/// Check the claims above on one fixture; returns the report lines and the failures.
fn check(name: &str, text: &str) -> (Vec<String>, Vec<String>) {
    let fx: serde_json::Value = serde_json::from_str(text).unwrap();
    let psid = vec![f(&fx["psid_dot"]); 50];
    let mut report = Vec::new();
    let mut failures = Vec::new();
    for case in fx["cases"].as_array().unwrap() {
        let form = match case["cost_form"].as_str().unwrap() {
            "paper" => CostForm::Paper,
            _ => CostForm::Deviation,
        };
        let settings = LnmpcSettings {
            cost_form: form,
            ..LnmpcSettings::paper()
        };
        let mut solver = LnmpcSolver::new(settings).unwrap();
        let sols = case["solutions"].as_array().unwrap();
        let (mut agree, mut first_ok, mut maxit, mut worst_kkt) = (0usize, 0usize, 0usize, 0.0f64);
        let (mut worst_gap, mut aux_worse, mut more_starts) = (0.0f64, 0usize, 0usize);
        for sol in sols {
            let st = sol["state"].as_array().unwrap();
            let chi0 = [f(&st[0]), f(&st[1]), f(&st[2])];
            let prob = OcpProblem {
                chi0,
                psid_dot: &psid,
                params: OcpParams::default(),
                prev_inputs: &[],
            };
            // The auxiliary-law start alone, then the cold start (`vrpg ocp`'s): never worse.
            let aux = solver.solve(&prob, InitialGuess::Auxiliary).unwrap();
            let out = solver.solve(&prob, InitialGuess::Cold).unwrap();
            if out.cost > aux.cost {
                failures.push(format!(
                    "{name} {form:?} {chi0:?}: cold start {} worse than the auxiliary start {}",
                    out.cost, aux.cost
                ));
            }
            aux_worse += (aux.cost > out.cost * (1.0 + 1e-6)) as usize;
            // More work than the auxiliary start's solve: the cold start tried its other starts.
            // Without them it is that solve, pass for pass (docs/solver.md, "Far from the path").
            let more = out.work.gradient_passes > aux.work.gradient_passes;
            more_starts += more as usize;
            if !more && (out.work != aux.work || out.cost != aux.cost) {
                failures.push(format!(
                    "{name} {form:?} {chi0:?}: one start, but not the auxiliary start's solve"
                ));
            }
            if out.status == SolverStatus::MaxIterations {
                maxit += 1;
            }
            let kkt = solver.kkt_residual(&prob);
            worst_kkt = worst_kkt.max(kkt);
            let c_ref = f(&sol["cost"]);
            let gap = (out.cost - c_ref) / c_ref.abs().max(1e-12);
            worst_gap = worst_gap.max(gap);
            if gap <= 1e-6 {
                agree += 1;
                let fi = sol["first_input"].as_array().unwrap();
                let d = (out.first_input[0] - f(&fi[0]))
                    .abs()
                    .max((out.first_input[1] - f(&fi[1])).abs());
                if d <= 1e-4 {
                    first_ok += 1;
                } else {
                    failures.push(format!(
                        "{name} {form:?} {chi0:?}: first input off by {d:.2e}"
                    ));
                }
            }
            if kkt > 1e-5 {
                failures.push(format!(
                    "{name} {form:?} {chi0:?}: KKT residual {kkt:.2e} ({:?} after {} iterations)",
                    out.status, out.iterations
                ));
            }
        }
        let n = sols.len();
        report.push(format!(
            "{name} {form:?}: {n} states, {agree} within 1e-6 of IPOPT's best ({first_ok} with the first input within 1e-4), {maxit} at max-iterations, worst cost gap {worst_gap:.2e}, worst KKT residual {worst_kkt:.2e}; the auxiliary-law start alone is worse on {aux_worse}; more starts tried on {more_starts}"
        ));
        if maxit > 0 {
            failures.push(format!(
                "{name} {form:?}: {maxit} solves ended at max-iterations"
            ));
        }
        if (agree as f64) < 0.99 * n as f64 {
            failures.push(format!(
                "{name} {form:?}: only {agree}/{n} costs within 1e-6 of IPOPT's best"
            ));
        }
    }
    (report, failures)
}

#[test]
fn far_states_converge_to_ipopts_best_and_are_stationary() {
    let mut report = Vec::new();
    let mut failures = Vec::new();
    for (name, text) in [
        ("seed 11", include_str!("fixtures/lnmpc_ipopt_far.json")),
        (
            "seed 12",
            include_str!("fixtures/lnmpc_ipopt_far_holdout.json"),
        ),
    ] {
        let (r, f) = check(name, text);
        report.extend(r);
        failures.extend(f);
    }
    println!("{}", report.join("\n"));
    assert!(
        failures.is_empty(),
        "{}\n{}",
        report.join("\n"),
        failures.join("\n")
    );
}
