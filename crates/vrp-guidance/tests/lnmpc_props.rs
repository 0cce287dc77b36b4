//! Properties of the LNMPC solver over random states, parameters and warm starts (proptest): the
//! returned first input is finite, inside the box, satisfies the stage-0 CLF constraint (clf = first),
//! and no call panics — for both formulations (the smooth one with random weights, CLF reference
//! inset, slack, rate limit and a random previously applied input, which may lie outside the box).
//! These hold by construction of the projection, whatever the iteration count. The paper's
//! formulation claims (39e) exactly; the smooth one claims (39e) against `h` clipped into the inset
//! box and then into the reachable box around the applied input, plus the slack ε, and a first input
//! within one rate step of the applied one — re-derived here from the settings by hand.

use proptest::prelude::*;
use vrp_guidance::guidance::{InputBox, LyapunovGains};
use vrp_guidance::solver::ocp::clf_g;
use vrp_guidance::solver::{
    ClfMode, CostForm, InitialGuess, LnmpcSettings, LnmpcSolver, OcpParams, OcpProblem, SolverMode,
    SolverStatus,
};

proptest! {
    #![proptest_config(ProptestConfig::with_cases(96))]
    #[test]
    fn first_input_is_finite_in_box_and_clf_feasible(
        x in -60.0f64..60.0, y in -60.0f64..60.0, psi in -3.2f64..3.2,
        ud in 0.05f64..2.0, ex in 0.05f64..3.0, k1 in 0.05f64..5.0, k2 in 0.05f64..5.0,
        u_lo in -1.0f64..0.5, u_w in 0.01f64..2.0, r_lo in -1.0f64..0.0, r_w in 0.01f64..1.5,
        psid in -0.3f64..0.3, n in 1usize..40, deviation in any::<bool>(), rti in any::<bool>(),
        guess_seed in prop::collection::vec((-3.0f64..3.0, -3.0f64..3.0), 40),
        use_guess in any::<bool>(),
        smooth in any::<bool>(), w_u in 0.0f64..50.0, w_r in 0.0f64..50.0, dq in 0.0f64..100.0,
        prev in prop::option::of((-2.0f64..2.0, -1.0f64..1.0)),
        m_u in 0.0f64..0.45, m_r in 0.0f64..0.45, slack in 0.0f64..0.1,
        rate in prop::option::of((0.01f64..5.0, 0.01f64..5.0)),
    ) {
        let params = OcpParams {
            ud, ex,
            input_box: InputBox { u_min: u_lo, u_max: u_lo + u_w, r_min: r_lo, r_max: r_lo + r_w },
            gains: LyapunovGains { k1, k2 },
        };
        let settings = LnmpcSettings {
            horizon_steps: n,
            cost_form: if deviation { CostForm::Deviation } else { CostForm::Paper },
            clf: ClfMode::First,
            mode: if rti { SolverMode::Rti } else { SolverMode::Converged },
            max_iterations: 200,
            time_budget_us: None,
            increment_weight: [w_u, w_r],
            added_q_diag: [dq, dq, 0.5 * dq],
            clf_reference_margin: [m_u, m_r],
            clf_slack: slack,
            input_rate_limit: rate.map(|(a, b)| [a, b]),
            ..if smooth { LnmpcSettings::default() } else { LnmpcSettings::paper() }
        };
        let psid_v = vec![psid; n];
        let prev_v: Vec<[f64; 2]> = prev.map(|(a, b)| vec![[a, b]]).unwrap_or_default();
        let guess: Vec<[f64; 2]> = guess_seed.iter().take(n).map(|&(a, b)| [a, b]).collect();
        let mut solver = LnmpcSolver::new(settings).unwrap();
        let prob = OcpProblem { chi0: [x, y, psi], psid_dot: &psid_v, params, prev_inputs: &prev_v };
        let g = if use_guess { InitialGuess::Given(&guess) } else { InitialGuess::Auxiliary };
        for _ in 0..2 {
            let out = solver.solve(&prob, g).unwrap();
            prop_assert!(out.status != SolverStatus::NumericalFailure);
            let [u, r] = out.first_input;
            prop_assert!(u.is_finite() && r.is_finite());
            let b = &params.input_box;
            prop_assert!(u >= b.u_min && u <= b.u_max && r >= b.r_min && r <= b.r_max);
            let scale = 1.0 + x.abs() + y.abs();
            if smooth {
                // The reachable interval of one input around the applied one (the nearest box
                // point when the applied one lies more than a step outside).
                let reach = |lo: f64, hi: f64, c: f64, d: f64| {
                    let (l, h) = (lo.max(c - d), hi.min(c + d));
                    if l <= h { (l, h) } else { let m = c.clamp(lo, hi); (m, m) }
                };
                let (mut b0, mut reference) = (*b, *b);
                let (du, dr) = (m_u * (b.u_max - b.u_min), m_r * (b.r_max - b.r_min));
                reference.u_min += du;
                reference.u_max -= du;
                reference.r_min += dr;
                reference.r_max -= dr;
                if let (Some((pu, pr)), Some((au, ar))) = (prev, rate) {
                    let dt = 0.1; // LnmpcSettings::default().dt
                    (b0.u_min, b0.u_max) = reach(b.u_min, b.u_max, pu, au * dt);
                    (b0.r_min, b0.r_max) = reach(b.r_min, b.r_max, pr, ar * dt);
                    let tol = 1e-12 * (1.0 + pu.abs() + pr.abs());
                    prop_assert!(u >= b0.u_min - tol && u <= b0.u_max + tol, "u₀ {u} outside [{}, {}]", b0.u_min, b0.u_max);
                    prop_assert!(r >= b0.r_min - tol && r <= b0.r_max + tol, "r₀ {r} outside [{}, {}]", b0.r_min, b0.r_max);
                }
                let (uh, rh) = LyapunovGains { k1, k2 }.clipped(x, y, psi, ud, ex, &reference);
                let (uh, rh) = (uh.clamp(b0.u_min, b0.u_max), rh.clamp(b0.r_min, b0.r_max));
                let gv = x * (uh - u) + y * ex * (rh - r);
                prop_assert!(gv <= slack + 1e-9 * scale, "g0 = {gv}, slack {slack}");
            } else {
                let gv = clf_g(&prob.chi0, out.first_input, &params).0;
                prop_assert!(gv <= 1e-9 * scale, "g0 = {gv}");
            }
            prop_assert!(out.cost.is_finite());
        }
        // Warm (shifted) start after a solve must be equally valid.
        let out = solver.solve(&prob, InitialGuess::Shifted).unwrap();
        prop_assert!(out.first_input[0].is_finite());
    }

    #[test]
    fn bad_input_is_an_error_not_a_panic(x in prop::num::f64::ANY, w in prop::num::f64::ANY) {
        let mut solver = LnmpcSolver::new(LnmpcSettings { horizon_steps: 5, ..LnmpcSettings::paper() }).unwrap();
        let psid = vec![w; 5];
        let prob = OcpProblem { chi0: [x, 1.0, 0.0], psid_dot: &psid, params: OcpParams::default(), prev_inputs: &[] };
        let r = solver.solve(&prob, InitialGuess::Auxiliary);
        if x.is_finite() && w.is_finite() {
            prop_assert!(r.is_ok());
        } else {
            prop_assert!(r.is_err());
        }
    }
}
