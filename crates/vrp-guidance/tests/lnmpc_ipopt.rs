//! The LNMPC solver (`converged` mode) against CasADi + IPOPT (tol 1e-10, multiple shooting, several
//! starts), fixture written by `scripts/reference/ocp_ipopt.py` (independent of the Rust code).
//!
//! Criteria: first input within 1e-4, optimal cost within 1e-6 relative, box exact, stage-0
//! CLF to 1e-9. Where IPOPT found several local minima the comparison is against the best one.
//! `clf = "all"` (softened, non-convex) is checked for feasibility at every state and for optimality
//! where the Rust solver reaches the best IPOPT minimum; states where it stops in a worse local minimum
//! are printed and counted (a bounded number is tolerated, see `ALL_WORSE_MAX`).

use serde_json::Value;
use vrp_guidance::guidance::{InputBox, LyapunovGains};
use vrp_guidance::solver::ocp::clf_g;
use vrp_guidance::solver::{
    ClfMode, CostForm, InitialGuess, LnmpcSettings, LnmpcSolver, OcpParams, OcpProblem,
};

/// `clf = first | off` (and one case with a terminal weight).
const FIXTURE: &str = include_str!("fixtures/lnmpc_ipopt.json");
/// `clf = all` (IPOPT limited to 500 iterations there: the clipped h makes the constraint non-smooth).
const FIXTURE_ALL: &str = include_str!("fixtures/lnmpc_ipopt_clf_all.json");
/// Largest tolerated share of CLF-all states where our local minimum is worse than IPOPT's best.
const ALL_WORSE_MAX: f64 = 0.25;

fn f(v: &Value) -> f64 {
    v.as_f64().expect("number")
}

#[test]
fn converged_mode_matches_ipopt_on_every_case() {
    let doc: Value = serde_json::from_str(FIXTURE).unwrap();
    let doc_all: Value = serde_json::from_str(FIXTURE_ALL).unwrap();
    let base = &doc["base_settings"];
    assert_eq!(base, &doc_all["base_settings"]);
    let params = OcpParams {
        ud: f(&base["ud"]),
        ex: f(&base["ex"]),
        input_box: InputBox {
            u_min: f(&base["u_min"]),
            u_max: f(&base["u_max"]),
            r_min: f(&base["r_min"]),
            r_max: f(&base["r_max"]),
        },
        gains: LyapunovGains {
            k1: f(&base["k1"]),
            k2: f(&base["k2"]),
        },
    };
    let mut failures = Vec::new();
    let mut all_worse = 0usize;
    let mut all_total = 0usize;
    let cases = doc["cases"]
        .as_array()
        .unwrap()
        .iter()
        .chain(doc_all["cases"].as_array().unwrap());
    for case in cases {
        let cost_form = match case["cost_form"].as_str().unwrap() {
            "paper" => CostForm::Paper,
            _ => CostForm::Deviation,
        };
        let clf = match case["clf"].as_str().unwrap() {
            "first" => ClfMode::First,
            "all" => ClfMode::All,
            _ => ClfMode::Off,
        };
        let terminal_diag = case["terminal_diag"]
            .as_array()
            .map(|a| [f(&a[0]), f(&a[1]), f(&a[2])]);
        let n = base["horizon_steps"].as_u64().unwrap() as usize;
        let settings = LnmpcSettings {
            cost_form,
            clf,
            terminal_diag,
            horizon_steps: n,
            dt: f(&base["dt"]),
            clf_soft_weight: f(&base["clf_soft_weight"]),
            tolerance: 1e-9,
            max_iterations: 20_000,
            time_budget_us: None,
            ..LnmpcSettings::paper()
        };
        let psid = vec![f(&case["psid_dot"]); n];
        let mut solver = LnmpcSolver::new(settings).unwrap();
        let (mut worst_u, mut worst_c, mut max_it) = (0.0f64, 0.0f64, 0u32);
        let label = format!(
            "{:?}/{:?}/psid={:.4}/P={:?}",
            cost_form,
            clf,
            psid[0],
            terminal_diag.is_some()
        );
        for sol in case["solutions"].as_array().unwrap() {
            let st = sol["state"].as_array().unwrap();
            let chi0 = [f(&st[0]), f(&st[1]), f(&st[2])];
            let prob = OcpProblem {
                chi0,
                psid_dot: &psid,
                params,
                prev_inputs: &[],
            };
            let out = solver.solve(&prob, InitialGuess::Auxiliary).unwrap();
            max_it = max_it.max(out.iterations);
            // Box exact, CLF to 1e-9, on every stage input.
            let bx = &params.input_box;
            for v in solver.inputs() {
                if !(v[0] >= bx.u_min && v[0] <= bx.u_max && v[1] >= bx.r_min && v[1] <= bx.r_max) {
                    failures.push(format!("{label} {chi0:?}: input {v:?} outside the box"));
                }
            }
            if clf != ClfMode::Off {
                let g = clf_g(&chi0, out.first_input, &params).0;
                if g > 1e-9 {
                    failures.push(format!("{label} {chi0:?}: CLF g0 = {g:e} > 1e-9"));
                }
            }
            let fi = sol["first_input"].as_array().unwrap();
            let du = (out.first_input[0] - f(&fi[0]))
                .abs()
                .max((out.first_input[1] - f(&fi[1])).abs());
            let c_ref = f(&sol["cost"]);
            let dc = (out.cost - c_ref) / c_ref.abs().max(1e-12);
            let several = sol["local_minima"].as_array().unwrap().len() > 1;
            let ok = du <= 1e-4 && dc.abs() <= 1e-6;
            if clf == ClfMode::All {
                all_total += 1;
            }
            if !ok {
                if dc < -1e-6 {
                    // Lower than IPOPT's best: IPOPT stopped in a worse local minimum from all starts.
                    eprintln!("{label} {chi0:?}: Rust cost {:.9} below IPOPT best {c_ref:.9} (several minima: {several})", out.cost);
                } else if clf == ClfMode::All {
                    all_worse += 1;
                    eprintln!("{label} {chi0:?}: CLF-all local minimum {:.9} vs IPOPT best {c_ref:.9}, du {du:.2e} (IPOPT minima: {:?})", out.cost, sol["local_minima"]);
                } else {
                    failures.push(format!(
                        "{label} {chi0:?}: du = {du:.3e}, dcost = {dc:.3e} (status {:?}, it {}, IPOPT minima {:?})",
                        out.status, out.iterations, sol["local_minima"]
                    ));
                }
            } else {
                worst_u = worst_u.max(du);
                worst_c = worst_c.max(dc.abs());
            }
        }
        eprintln!("{label}: worst |du| {worst_u:.2e}, worst rel dcost {worst_c:.2e}, max iterations {max_it}");
    }
    eprintln!("CLF-all: {all_worse}/{all_total} states in a worse local minimum than IPOPT's best");
    assert!(
        failures.is_empty(),
        "{} failures:\n{}",
        failures.len(),
        failures.join("\n")
    );
    assert!(
        (all_worse as f64) <= ALL_WORSE_MAX * all_total as f64,
        "CLF-all: {all_worse}/{all_total} worse local minima"
    );
}
