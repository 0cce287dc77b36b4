//! The LNMPC guidance law (paper Eq. 39): a nonlinear MPC on the VRP error dynamics (36) with the
//! control-Lyapunov constraint (39e) against the clipped auxiliary law (43). The OCP and its solver are in
//! [`crate::solver`]; this module builds the problem from the guidance context, warm-starts, and falls
//! back to the auxiliary law.
//!
//! Per guidance step:
//! 1. `χ̂ = [x_e, y_e, ψ_e]` from the context (ψ_e already uses the observer's β̂, Eq. 21).
//! 2. `ψ̇_d` along the horizon: ζ advances at `U_d` by Eq. (8) from the current ζ (RK4 per stage), and
//!    stage k uses `γ̇_d = κ(ζ)·U_d` at the stage midpoint (β̂ held over the horizon, so ψ̇_d = γ̇_d).
//!    Never frozen at the current instant (`docs/design/modelling.md` §4).
//!
//!    With [`crate::solver::SideslipPrediction::Drift`] (the smooth formulation's default) the
//!    measured ground sway is instead held as a drift in NED ([`super::drift`]): the OCP gets
//!    `U_d → W`, `ψ_e → γ_w − ψ` and `ψ̇_d → γ̇_w` per stage, and β̂ is not used. The predicted
//!    errors the law exposes ([`Guidance::predicted_errors`]) are mapped back to the paper's
//!    `ψ_e = γ_d − β̂ − ψ`, so that drawing them ([`crate::vrp::predicted_poses`]) is the same for
//!    both.
//! 3. Solve from the previous solution shifted by one stage (or cold from the auxiliary-law rollout).
//! 4. Apply the first input — unless the solve failed numerically, ran past its time budget, or gave
//!    a non-finite or out-of-box input: then the clipped auxiliary law (43) is applied, which satisfies
//!    the CLF constraint by construction, and [`GuidanceReport::fallback`] is set (the simulator counts
//!    it in [`crate::sim::RunSummary::fallbacks`]). `max-iterations` is not a failure: the returned
//!    sequence is feasible (in the box, CLF satisfied) by construction of the solver.

use super::drift::DriftFrame;
use super::{Guidance, GuidanceCommand, GuidanceContext, GuidanceReport, LyapunovGains};
use crate::solver::{
    InitialGuess, LnmpcSettings, LnmpcSolver, OcpParams, OcpProblem, SolveOutcome, SolverStatus,
};
use crate::ConfigError;

/// The LNMPC guidance law.
///
/// ```
/// use vrp_guidance::guidance::{Guidance, GuidanceContext, InputBox, LnmpcGuidance, LyapunovGains, Reference};
/// use vrp_guidance::path::{Circle, Path};
/// use vrp_guidance::solver::LnmpcSettings;
/// use vrp_guidance::vrp::vrp_errors;
///
/// // Paper Eq. (39) with the §6.1 settings; the gains k₁ = 0.8, k₂ = 1 of Eq. (43) are the CLF reference.
/// let mut law = LnmpcGuidance::new(LnmpcSettings::paper(), LyapunovGains::default())?;
/// let path = Circle::new([0.0, 0.0], 30.0)?;
/// let reference = Reference::default(); // U_d = 0.5 m/s, E_x = 0.8 m
/// let eta = [20.0, 0.0, 0.0]; // the paper's start: (x_e, y_e, ψ_e) = (9.2 m, 0, 90°)
/// let point = path.eval(0.0);
/// let errors = vrp_errors(&eta, &point, reference.ex, reference.ud, 0.0);
/// let ctx = GuidanceContext {
///     t: 0.0, dt: 0.1, eta, nu: [0.0; 3], path: &path, zeta: 0.0, point, reference,
///     beta_hat: 0.0, errors, input_box: InputBox::default(),
/// };
/// let cmd = law.step(&ctx);
/// assert!(!law.report().fallback);
/// // With y_e = 0 the stage-0 CLF constraint (39e) reads x_e (u_h − u₀) ≤ 0, and u_h = U_d cos ψ_e +
/// // k₁ x_e = 7.36 clips to the box's 1 m/s: so u₀ must be 1 m/s exactly.
/// assert!((cmd.u_ref - 1.0).abs() < 1e-9, "{}", cmd.u_ref);
/// assert!((-0.2..=0.2).contains(&cmd.r_ref));
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Debug, Clone)]
pub struct LnmpcGuidance {
    solver: LnmpcSolver,
    gains: LyapunovGains,
    psid: Vec<f64>,
    report: GuidanceReport,
    last: Option<SolveOutcome>,
    has_prediction: bool,
    /// The commands applied over the last two guidance periods, most recent first (the smooth
    /// formulation's `v₋₁`, `v₋₂`); `prev_len` of them are valid.
    prev_inputs: [[f64; 2]; 2],
    prev_len: usize,
    /// Drift prediction only: `γ_d,k − γ_w,k − β̂` per predicted state (k = 0..N), which maps the
    /// solver's heading errors back to the paper's ψ_e, and the mapped states.
    heading_offset: Vec<f64>,
    predicted: Vec<[f64; 3]>,
}

impl LnmpcGuidance {
    /// A law with `settings` and the auxiliary-law gains `gains` (Eq. 43: CLF reference and fallback).
    pub fn new(settings: LnmpcSettings, gains: LyapunovGains) -> Result<Self, ConfigError> {
        gains.validate("guidance.lyapunov")?;
        let n = settings.horizon_steps;
        Ok(Self {
            solver: LnmpcSolver::new(settings)?,
            gains,
            psid: vec![0.0; n],
            report: GuidanceReport::default(),
            last: None,
            has_prediction: false,
            prev_inputs: [[0.0; 2]; 2],
            prev_len: 0,
            heading_offset: vec![0.0; n + 1],
            predicted: vec![[0.0; 3]; n + 1],
        })
    }

    /// The solver (settings, last input sequence, predicted states).
    pub fn solver(&self) -> &LnmpcSolver {
        &self.solver
    }

    /// The last solver outcome, if the last step reached the solver.
    pub fn last_outcome(&self) -> Option<&SolveOutcome> {
        self.last.as_ref()
    }

    /// `ψ̇_d` per stage along the horizon (step 2 of the module docs), into `out`.
    ///
    /// Stage k: `ζ_{k+½} = RK4(ζ_k, δ/2)`, `ψ̇_d,k = κ(ζ_{k+½}) U_d`, `ζ_{k+1} = RK4(ζ_k, δ)` for
    /// `ζ̇ = U_d / ‖P_d′(ζ)‖` (Eq. 8), classical RK4 (Butcher 2016, §23). The two RK4 steps start at
    /// the same ζ_k, so they share their first evaluation: 8 path evaluations per stage, not 9, each
    /// through [`crate::path::Path::speed_and_curvature`] (closed form on a circle or a line). This
    /// runs once per guidance step; with a full path evaluation (a `sin_cos` and a `hypot`) each, its
    /// 400 evaluations for N = 50 cost as much as several solver passes.
    pub fn psid_along_horizon(ctx: &GuidanceContext<'_>, dt: f64, out: &mut [f64]) {
        let ud = ctx.reference.ud;
        let path = ctx.path;
        // As PathPoint::zeta_rate and PathPoint::gamma_rate.
        let rate = |z: f64| ud / path.speed_and_curvature(z).0;
        // RK4 from ζ over h with its first slope k₁ = ζ̇(ζ) given.
        let rk4_from = |z: f64, k1: f64, h: f64| {
            let k2 = rate(z + 0.5 * h * k1);
            let k3 = rate(z + 0.5 * h * k2);
            let k4 = rate(z + h * k3);
            z + h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        };
        let mut zeta = ctx.zeta;
        for w in out.iter_mut() {
            let k1 = rate(zeta);
            *w = path.speed_and_curvature(rk4_from(zeta, k1, 0.5 * dt)).1 * ud;
            zeta = rk4_from(zeta, k1, dt);
        }
    }
}

impl LnmpcGuidance {
    /// The OCP data the law builds from `ctx` (steps 1–2 of the module docs): returns `χ̂` and the
    /// problem parameters and writes `ψ̇_d` per stage into `psid` (length N). With
    /// [`LnmpcSettings::predicts_drift`] these are the drift frame's (`U_d → W`, `ψ_e → γ_w − ψ`,
    /// `ψ̇_d → γ̇_w`; [`super::drift`]) and `heading_offset` (length N + 1) receives
    /// `γ_d,k − γ_w,k − β̂`, which maps the predicted heading errors back to the paper's ψ_e; it is
    /// not touched otherwise. What a replay of the law's problems (the benchmarks) needs.
    pub fn ocp_data(
        settings: &LnmpcSettings,
        gains: LyapunovGains,
        ctx: &GuidanceContext<'_>,
        psid: &mut [f64],
        heading_offset: &mut [f64],
    ) -> ([f64; 3], OcpParams) {
        let e = &ctx.errors;
        let dt = settings.dt;
        Self::psid_along_horizon(ctx, dt, psid);
        let (ud, psi_e) = if settings.predicts_drift() {
            let ud = ctx.reference.ud;
            let f = DriftFrame::new(ud, e.gamma_d, ctx.eta[2], ctx.nu[1]);
            f.course_rates(ud, e.gamma_d, dt, psid, heading_offset);
            for off in heading_offset.iter_mut() {
                *off -= ctx.beta_hat;
            }
            (f.speed, f.heading_error(ctx.eta[2]))
        } else {
            (ctx.reference.ud, e.psi_e)
        };
        let params = OcpParams {
            ud,
            ex: ctx.reference.ex,
            input_box: ctx.input_box,
            gains,
        };
        ([e.x_e, e.y_e, psi_e], params)
    }
}

/// One LNMPC problem as the law builds it, owned (for replays of a recorded closed loop; the law
/// itself fills buffers it owns instead, [`LnmpcGuidance::ocp_data`]).
#[derive(Debug, Clone, PartialEq)]
pub struct LnmpcProblemData {
    /// `χ̂` (m, m, rad).
    pub chi0: [f64; 3],
    /// The problem parameters (`U_d` is the drift frame's W with the drift prediction).
    pub params: OcpParams,
    /// `ψ̇_d` per stage (rad/s), length N.
    pub psid: Vec<f64>,
}

impl LnmpcProblemData {
    /// The problem the law with `settings` and auxiliary-law `gains` builds from `ctx`
    /// ([`LnmpcGuidance::ocp_data`]; allocates).
    pub fn new(settings: &LnmpcSettings, gains: LyapunovGains, ctx: &GuidanceContext<'_>) -> Self {
        let n = settings.horizon_steps;
        let (mut psid, mut offsets) = (vec![0.0; n], vec![0.0; n + 1]);
        let (chi0, params) = LnmpcGuidance::ocp_data(settings, gains, ctx, &mut psid, &mut offsets);
        Self { chi0, params, psid }
    }

    /// The problem with `prev_inputs` (most recent first) as the previously applied inputs.
    pub fn problem<'a>(&'a self, prev_inputs: &'a [[f64; 2]]) -> OcpProblem<'a> {
        OcpProblem {
            chi0: self.chi0,
            psid_dot: &self.psid,
            params: self.params,
            prev_inputs,
        }
    }
}

impl Guidance for LnmpcGuidance {
    fn name(&self) -> &'static str {
        "lnmpc"
    }

    fn reset(&mut self) {
        self.solver.reset();
        self.report = GuidanceReport::default();
        self.last = None;
        self.has_prediction = false;
        self.prev_len = 0;
    }

    fn step(&mut self, ctx: &GuidanceContext<'_>) -> GuidanceCommand {
        let e = &ctx.errors;
        let (ex, bx) = (ctx.reference.ex, ctx.input_box);
        let (chi0, params) = Self::ocp_data(
            self.solver.settings(),
            self.gains,
            ctx,
            &mut self.psid,
            &mut self.heading_offset,
        );
        let (ud, psi_e) = (params.ud, chi0[2]);
        let prob = OcpProblem {
            chi0,
            psid_dot: &self.psid,
            params,
            prev_inputs: &self.prev_inputs[..self.prev_len],
        };
        let guess = if self.solver.settings().warm_start {
            InitialGuess::Shifted
        } else {
            InitialGuess::Auxiliary
        };
        let (u_h, r_h) = self.gains.clipped(e.x_e, e.y_e, psi_e, ud, ex, &bx);
        let fallback = GuidanceCommand {
            u_ref: u_h,
            r_ref: r_h,
        };
        let cmd = match self.solver.solve(&prob, guess) {
            Ok(out) => {
                let [u, r] = out.first_input;
                let usable = matches!(
                    out.status,
                    SolverStatus::Converged | SolverStatus::MaxIterations
                ) && u.is_finite()
                    && r.is_finite()
                    && u >= bx.u_min
                    && u <= bx.u_max
                    && r >= bx.r_min
                    && r <= bx.r_max;
                self.last = Some(out);
                self.has_prediction = out.status != SolverStatus::NumericalFailure;
                if self.solver.settings().predicts_drift() && self.has_prediction {
                    let states = self.solver.predicted_states();
                    for ((p, s), off) in self
                        .predicted
                        .iter_mut()
                        .zip(states)
                        .zip(&self.heading_offset)
                    {
                        *p = [s[0], s[1], crate::math::ssa(s[2] + off)];
                    }
                }
                self.report = GuidanceReport {
                    solve_time_us: Some(out.solve_time_us),
                    iterations: Some(out.iterations),
                    status: Some(out.status.code()),
                    cost: Some(out.cost),
                    clf_active: Some(out.clf_active),
                    fallback: !usable,
                    beta_estimate: None,
                };
                if usable {
                    GuidanceCommand { u_ref: u, r_ref: r }
                } else {
                    fallback
                }
            }
            Err(_) => {
                // Bad input (non-finite errors): nothing to optimise; the auxiliary law passes the
                // problem on, and the simulator's finiteness checks report it.
                self.last = None;
                self.has_prediction = false;
                self.report = GuidanceReport {
                    status: Some(SolverStatus::NumericalFailure.code()),
                    fallback: true,
                    ..GuidanceReport::default()
                };
                fallback
            }
        };
        self.prev_inputs = [[cmd.u_ref, cmd.r_ref], self.prev_inputs[0]];
        self.prev_len = (self.prev_len + 1).min(2);
        cmd
    }

    fn report(&self) -> GuidanceReport {
        self.report
    }

    fn predicted_errors(&self) -> Option<&[[f64; 3]]> {
        match (self.has_prediction, self.solver.settings().predicts_drift()) {
            (false, _) => None,
            (true, false) => Some(self.solver.predicted_states()),
            (true, true) => Some(&self.predicted),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::path::Circle;
    use crate::solver::FaultInjection;

    #[test]
    fn psid_along_horizon_is_curvature_times_speed_on_a_circle() {
        let c = Circle::new([0.0, 0.0], 30.0).unwrap();
        let point = crate::path::Path::eval(&c, 0.3);
        let ctx = GuidanceContext {
            t: 0.0,
            dt: 0.1,
            eta: [0.0; 3],
            nu: [0.0; 3],
            path: &c,
            zeta: 0.3,
            point,
            reference: super::super::Reference::default(),
            beta_hat: 0.0,
            errors: Default::default(),
            input_box: Default::default(),
        };
        let mut w = vec![0.0; 50];
        LnmpcGuidance::psid_along_horizon(&ctx, 0.1, &mut w);
        for v in w {
            assert!((v - 0.5 / 30.0).abs() < 1e-12, "{v}");
        }
    }

    #[test]
    fn psid_along_horizon_is_two_rk4_steps_per_stage() {
        // The shared first slope changes nothing: the same numbers, to the bit, as two separate RK4
        // steps of Eq. (8) per stage (the generic integrator of `crate::math`), on a path whose
        // curvature varies along the horizon.
        let path = crate::path::Lemniscate {
            center: [0.0, 0.0],
            a: 40.0,
            b: 30.0,
        };
        let zeta = 0.4;
        let point = crate::path::Path::eval(&path, zeta);
        let ctx = GuidanceContext {
            t: 0.0,
            dt: 0.1,
            eta: [0.0; 3],
            nu: [0.0; 3],
            path: &path,
            zeta,
            point,
            reference: super::super::Reference::default(),
            beta_hat: 0.0,
            errors: Default::default(),
            input_box: Default::default(),
        };
        let (n, dt, ud) = (80, 0.1, ctx.reference.ud);
        let mut w = vec![0.0; n];
        LnmpcGuidance::psid_along_horizon(&ctx, dt, &mut w);
        let mut f = |_t: f64, z: &[f64; 1]| [crate::path::Path::eval(&path, z[0]).zeta_rate(ud)];
        let mut z = [zeta];
        for (k, wk) in w.iter().enumerate() {
            let mid = crate::math::rk4(&mut f, 0.0, &z, 0.5 * dt);
            let expect = crate::path::Path::eval(&path, mid[0]).gamma_rate(ud);
            assert_eq!(*wk, expect, "stage {k}");
            z = crate::math::rk4(&mut f, 0.0, &z, dt);
        }
        let (lo, hi) = w
            .iter()
            .fold((f64::MAX, f64::MIN), |(a, b), v| (a.min(*v), b.max(*v)));
        assert!(
            hi - lo > 1e-3,
            "curvature varies along this horizon: {lo}..{hi}"
        );
    }

    #[test]
    fn predicted_headings_integrate_the_planned_yaw_rates_in_both_sideslip_models() {
        // Frame-independent invariant of the exposed prediction: mapped to poses the way horizon.csv
        // and the viewer do (`vrp::predicted_poses`, the paper's ψ_e = γ_d − β̂ − ψ), the heading
        // starts at the measured ψ and advances by δ·r_k with the planned yaw rates. Checks the
        // drift prediction's mapping back from γ_w − ψ (β̂ ≠ 0 and v ≠ 0, which it does not use).
        use crate::solver::SideslipPrediction;
        let c = Circle::new([0.0, 0.0], 30.0).unwrap();
        let (zeta, dt) = (0.3, 0.1);
        let point = crate::path::Path::eval(&c, zeta);
        let reference = super::super::Reference::default();
        let eta = [27.0 * zeta.cos() + 1.0, 27.0 * zeta.sin(), zeta + 1.9];
        let beta_hat = 0.2;
        let errors = crate::vrp::vrp_errors(&eta, &point, reference.ex, reference.ud, beta_hat);
        let ctx = GuidanceContext {
            t: 0.0,
            dt,
            eta,
            nu: [0.45, 0.3, 0.05],
            path: &c,
            zeta,
            point,
            reference,
            beta_hat,
            errors,
            input_box: Default::default(),
        };
        for side in [SideslipPrediction::Angle, SideslipPrediction::Drift] {
            let s = LnmpcSettings {
                sideslip_prediction: side,
                ..LnmpcSettings::default()
            };
            let mut g = LnmpcGuidance::new(s, LyapunovGains::default()).unwrap();
            g.step(&ctx);
            assert!(!g.report().fallback, "{side:?}");
            let predicted = g.predicted_errors().unwrap().to_vec();
            let poses = crate::vrp::predicted_poses(
                &c,
                zeta,
                reference.ud,
                reference.ex,
                beta_hat,
                dt,
                &predicted,
            );
            assert!(
                crate::math::ssa(poses[0][2] - eta[2]).abs() < 1e-12,
                "{side:?}"
            );
            let inputs = g.solver().inputs();
            assert_eq!(poses.len(), inputs.len() + 1);
            for (k, v) in inputs.iter().enumerate() {
                let turned = crate::math::ssa(poses[k + 1][2] - poses[k][2]);
                assert!(
                    (turned - dt * v[1]).abs() < 1e-9,
                    "{side:?} stage {k}: {turned} vs {}",
                    dt * v[1]
                );
            }
            // The two models plan differently here (a drift of 0.3 m/s, β̂ = 0.2 rad).
            if side == SideslipPrediction::Drift {
                assert!(predicted.iter().any(|x| (x[2] - errors.psi_e).abs() > 1e-3));
            }
        }
    }

    #[test]
    fn faults_trigger_the_counted_fallback() {
        let c = Circle::new([0.0, 0.0], 30.0).unwrap();
        let point = crate::path::Path::eval(&c, 0.0);
        for fault in [
            FaultInjection::NumericalFailure,
            FaultInjection::TimeOut,
            FaultInjection::NanOutput,
        ] {
            let s = LnmpcSettings {
                fault,
                fault_every: 2,
                horizon_steps: 10,
                ..Default::default()
            };
            let mut g = LnmpcGuidance::new(s, LyapunovGains::default()).unwrap();
            let errors = crate::vrp::VrpErrors {
                x_e: 2.0,
                y_e: -1.0,
                psi_e: 0.4,
                ..Default::default()
            };
            let ctx = GuidanceContext {
                t: 0.0,
                dt: 0.1,
                eta: [0.0; 3],
                nu: [0.0; 3],
                path: &c,
                zeta: 0.0,
                point,
                reference: super::super::Reference::default(),
                beta_hat: 0.0,
                errors,
                input_box: Default::default(),
            };
            let h = LyapunovGains::default().clipped(2.0, -1.0, 0.4, 0.5, 0.8, &Default::default());
            let c1 = g.step(&ctx);
            assert!(!g.report().fallback, "{fault:?}: first solve is clean");
            let c2 = g.step(&ctx);
            assert!(g.report().fallback, "{fault:?}: second solve is faulted");
            assert_eq!(
                (c2.u_ref, c2.r_ref),
                h,
                "{fault:?}: fallback is the clipped law"
            );
            assert!(c1.u_ref.is_finite());
        }
    }
}
