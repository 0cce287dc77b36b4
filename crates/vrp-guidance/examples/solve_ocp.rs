//! Solve one LNMPC optimal control problem (paper Eq. 39) directly, without a simulation.
//!
//! ```sh
//! cargo run --release -p vrp-guidance --example solve_ocp
//! ```
//!
//! The state is the paper's initial error (x_e, y_e, ψ_e) = (9.2 m, 0, 90°) (docs/design/modelling.md
//! §4), ψ̇_d = U_d/R on the R = 30 m circle. The checks do not trust the solver: the first input is
//! tested against the box (39d) and against the CLF constraint (39e) written out again here from the
//! auxiliary law (43) (docs/design/ocp.md).

use vrp_guidance::guidance::{InputBox, LyapunovGains};
use vrp_guidance::solver::{
    InitialGuess, LnmpcSettings, LnmpcSolver, OcpParams, OcpProblem, SolverStatus,
};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let settings = LnmpcSettings::paper(); // Eq. (39), paper §6.1: N = 50, δ = 0.1 s, Q, R, `paper` cost, CLF at stage 0
    let mut solver = LnmpcSolver::new(settings.clone())?;
    let params = OcpParams::default(); // U_d = 0.5 m/s, E_x = 0.8 m, box u ∈ [0, 1], r ∈ [−0.2, 0.2]
    let psid_dot = vec![params.ud / 30.0; settings.horizon_steps];
    let chi0 = [9.2, 0.0, std::f64::consts::FRAC_PI_2];
    let problem = OcpProblem {
        chi0,
        psid_dot: &psid_dot,
        params,
        prev_inputs: &[],
    };
    let out = solver.solve(&problem, InitialGuess::Auxiliary)?;
    let [u0, r0] = out.first_input;
    println!(
        "status {:?} after {} iterations ({:.0} µs): u0 = {u0:.4} m/s, r0 = {r0:.4} rad/s, J = {:.4}",
        out.status, out.iterations, out.solve_time_us, out.cost
    );
    let end = solver
        .predicted_states()
        .last()
        .expect("N + 1 predicted states");
    println!(
        "predicted error after 5 s: x_e = {:.3} m, y_e = {:.3} m, psi_e = {:.3} rad",
        end[0], end[1], end[2]
    );

    assert_eq!(out.status, SolverStatus::Converged);
    let bx = InputBox::default();
    assert!((bx.u_min..=bx.u_max).contains(&u0) && (bx.r_min..=bx.r_max).contains(&r0));
    // (39e) at the first stage: V̇₁(χ, v₀) ≤ V̇₁(χ, h(χ)) with V₁ = ½(x_e² + y_e²) and h = clipped (43).
    let k = LyapunovGains::default();
    let (x, y, p) = (chi0[0], chi0[1], chi0[2]);
    let uh = (0.5 * p.cos() + k.k1 * x).clamp(bx.u_min, bx.u_max);
    let rh = ((0.5 * p.sin() + k.k2 * y) / 0.8).clamp(bx.r_min, bx.r_max);
    let vdot = |u: f64, r: f64| x * (0.5 * p.cos() - u) + y * (0.5 * p.sin() - 0.8 * r);
    assert!(
        vdot(u0, r0) <= vdot(uh, rh) + 1e-9,
        "CLF constraint violated"
    );
    // The predicted along-track error must shrink over the horizon from its 9.2 m start.
    assert!(end[0].abs() < chi0[0]);
    Ok(())
}

#[test]
fn example_runs() {
    main().unwrap();
}
