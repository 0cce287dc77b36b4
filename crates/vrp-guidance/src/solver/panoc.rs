//! PANOC (Stella, Themelis, Sopasakis & Patrinos 2017) specialised to the LNMPC OCP.
//!
//! With `T(U) = Π(U − γ∇J(U))` the projected-gradient map and `R(U) = U − T(U)` its fixed-point
//! residual, each iteration (`converged` mode)
//! 1. checks the Lipschitz estimate `L` on the descent lemma at `T(U)` (halving `γ = 0.95/L` if
//!    needed); its cost pass at `T(U)` also gives the cost and predicted states a solve returns;
//! 2. stops when `‖R(U)‖∞/γ ≤ tol` (the returned sequence is `T(U)`, always feasible);
//! 3. takes `U⁺ = U − (1 − τ)R(U) + τ d`, `d = Π(U + d_N) − U` with the structured Newton
//!    direction `d_N` of `LnmpcSolver::gn_direction` (L-BFGS, `d = −H R(U)` with pairs
//!    `s = U⁺ − U`, `y = R(U⁺) − R(U)`, once it has been cut back `GN_REJECTS` times), halving τ
//!    (down to ⅛, then 0) until the forward–backward envelope
//!    `φ_γ(U) = J(U) − ∇J(U)ᵀR(U) + ‖R(U)‖²/(2γ)` decreases by `σ‖R(U)‖²`; `τ = 0` is the plain
//!    projected-gradient step, which always passes, so the method is globally convergent to a
//!    stationary point.
//!
//! A warm start is the previous solution shifted by one stage and corrected to first order for the
//! measured state (`LnmpcSolver::tangential_predictor`), with the previous step size. `rti` mode
//! takes a fixed number of projected Gauss–Newton steps from it instead (`rti_iterations`). Every
//! solve counts its passes ([`SolveWork`]).
//!
//! All buffers are allocated in [`LnmpcSolver::new`]; [`LnmpcSolver::solve`] does not allocate.

use super::ocp::{
    project_stage0, small_angle_sin_cos, stage_map, Objective, OcpParams, OcpProblem,
};
use super::{ClfMode, FaultInjection, LnmpcSettings, OcpError, SolverMode, SolverStatus};
use crate::auxiliary::InputBox;
use crate::ConfigError;
use std::time::Instant;

/// Gauss–Newton directions cut back by the line search this many times in one solve switch the
/// solve over to L-BFGS (measured best of 1, 2, 5, 15, 40 and never; docs/solver.md).
const GN_REJECTS: u32 = 15;

/// The line search tries `τ = 1, ½, ¼, ⅛` and then takes the projected-gradient step `τ = 0`
/// (which always passes): at most 5 gradient passes per iteration. Measured against 1/1024 (the
/// earlier limit, up to 12) and ¼, ½, 1 on the replay of both presets: the same mean work, the
/// largest step's 37 gradient passes down to 23; with 1 (no halving) GN was given up for L-BFGS in
/// a few near-path steps (`docs/solver.md`).
const TAU_MIN: f64 = 0.125;

/// At most this many halvings of the step size γ by the Lipschitz check in one solve (the check
/// then accepts γ as it is); with a warm start there is about one per closed-loop run.
const MAX_HALVINGS: u32 = 60;

/// Where a solve starts.
#[derive(Debug, Clone, Copy)]
pub enum InitialGuess<'a> {
    /// Cold start: the auxiliary law (43), clipped, applied in closed loop along the horizon.
    Auxiliary,
    /// Warm start: the previous solution shifted by one stage (last input repeated); the auxiliary-law
    /// rollout if there is no previous solution.
    Shifted,
    /// Cold start that looks for a better local minimum where one is expected: solve from the
    /// auxiliary law (43) rolled out over the horizon ([`Self::Auxiliary`]); if that solution
    /// *stops* — some stage `k < N − 1` has its surge input at the box's lower bound — solve also from
    /// the steady input `[U_d, ψ̇_d,k]` ([`Self::Steady`]) and zero input ([`Self::Zero`]), and keep the
    /// lowest cost. Far from the path the problem has several local minima, and they are those of
    /// a vehicle that stops and turns either way (`docs/solver.md`, "Far from the path", with the
    /// measured agreement with IPOPT). The kept solution is never worse than the auxiliary start's.
    /// One solve's work where the solution does not stop (near the path, always), up to three
    /// where it does: for tools (`vrpg ocp`) and a law's own first step if it wants it.
    Cold,
    /// A given sequence of N inputs `[u, r]` (projected onto the feasible set first).
    Given(&'a [[f64; 2]]),
    /// The steady input `[U_d, ψ̇_d,k]` at every stage, clipped into the box (one of [`Self::Cold`]'s).
    Steady,
    /// Zero input, clipped into the box (one of [`Self::Cold`]'s).
    Zero,
}

/// The outcome of one solve (the input sequence is in [`LnmpcSolver::inputs`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SolveOutcome {
    /// How it ended.
    pub status: SolverStatus,
    /// PANOC iterations taken.
    pub iterations: u32,
    /// Objective `J` at the returned inputs.
    pub cost: f64,
    /// Wall time (µs).
    pub solve_time_us: f64,
    /// Whether the stage-0 CLF constraint is active (binding within 1e-9 relative) at the solution.
    pub clf_active: bool,
    /// The first input `[u₀, r₀]` (m/s, rad/s).
    pub first_input: [f64; 2],
    /// Final fixed-point residual `‖R‖∞/γ`.
    pub residual: f64,
    /// Objective evaluations with gradient (forward + adjoint passes).
    pub gradient_evaluations: u32,
    /// The work of the solve counted in passes over the horizon, deterministic (unlike
    /// [`Self::solve_time_us`]): see [`SolveWork`].
    pub work: SolveWork,
}

/// The work of one solve counted in O(N) passes over the horizon: a machine-independent cost
/// measure next to the wall time. One *baseline pass* is one [`Self::gradient_passes`] unit (a
/// forward RK4 rollout with sensitivities and the adjoint sweep, `Objective::cost_grad`); a cost pass
/// (forward rollout only) and a Gauss–Newton direction (one Riccati recursion) cost a fraction of it
/// (measured in `BENCHMARKS.md`, "LNMPC solver").
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct SolveWork {
    /// Objective + gradient evaluations (forward + adjoint passes) = [`SolveOutcome::gradient_evaluations`].
    pub gradient_passes: u32,
    /// Objective-only evaluations (forward rollouts without sensitivities).
    pub cost_passes: u32,
    /// Gauss–Newton directions computed (Riccati recursions).
    pub gn_directions: u32,
    /// Gauss–Newton directions the line search cut back (τ < 1).
    pub gn_cutbacks: u32,
    /// L-BFGS directions computed (`rti` mode, a failed Riccati recursion, or after the switch from
    /// Gauss–Newton to L-BFGS).
    pub lbfgs_directions: u32,
    /// Halvings of the step size γ by the Lipschitz check.
    pub step_halvings: u32,
}

/// The LNMPC solver with its workspace.
#[derive(Debug, Clone)]
pub struct LnmpcSolver {
    settings: LnmpcSettings,
    obj: Objective,
    // Iterates (flat 2N).
    u: Vec<f64>,
    grad: Vec<f64>,
    ubar: Vec<f64>,
    r: Vec<f64>,
    u_new: Vec<f64>,
    grad_new: Vec<f64>,
    ubar_new: Vec<f64>,
    r_new: Vec<f64>,
    d: Vec<f64>,
    /// The best solution of a multi-start cold solve ([`InitialGuess::Cold`]).
    best_u: Vec<f64>,
    // L-BFGS ring buffer.
    s_mem: Vec<f64>,
    y_mem: Vec<f64>,
    rho_mem: Vec<f64>,
    alpha: Vec<f64>,
    mem_len: usize,
    mem_head: usize,
    // Rollout scratch: `states`/`sens` at the current iterate `u` (the Gauss–Newton linearisation),
    // `states_bar` for the cost-only rollouts at `ubar`.
    states: Vec<[f64; 3]>,
    states_bar: Vec<[f64; 3]>,
    sens: Vec<[f64; 15]>,
    // Gauss–Newton direction: free-input basis per stage and the Riccati feedback `w = K δχ + k`.
    gn_basis: Vec<FreeBasis>,
    gn_gain: Vec<[[f64; 5]; 2]>,
    gn_ff: Vec<[f64; 2]>,
    // The solution.
    sol: Vec<[f64; 2]>,
    sol_states: Vec<[f64; 3]>,
    has_solution: bool,
    solves: u64,
    /// Lipschitz estimate at the end of the last solve (0: none), carried into warm starts.
    lip: f64,
    /// Work counters of the solve in progress.
    work: SolveWork,
    /// Newton (structured second-order) directions instead of Gauss–Newton ones.
    newton: bool,
    /// The same for the steps of `rti` mode.
    rti_newton: bool,
    /// Whether `gn_basis`, `gn_gain` and `sens` hold the last solve's final linearisation (for the
    /// first-order warm start `tangential_predictor`).
    predictor_ok: bool,
}

impl LnmpcSolver {
    /// A solver for `settings` (validated); allocates its whole workspace here.
    pub fn new(settings: LnmpcSettings) -> Result<Self, ConfigError> {
        settings.validate()?;
        let n = settings.horizon_steps;
        let m = settings.lbfgs_memory;
        let z = vec![0.0; 2 * n];
        Ok(Self {
            obj: Objective::new(&settings),
            settings,
            u: z.clone(),
            grad: z.clone(),
            ubar: z.clone(),
            r: z.clone(),
            u_new: z.clone(),
            grad_new: z.clone(),
            ubar_new: z.clone(),
            r_new: z.clone(),
            best_u: z.clone(),
            d: z,
            s_mem: vec![0.0; m * 2 * n],
            y_mem: vec![0.0; m * 2 * n],
            rho_mem: vec![0.0; m],
            alpha: vec![0.0; m],
            mem_len: 0,
            mem_head: 0,
            states: vec![[0.0; 3]; n + 1],
            states_bar: vec![[0.0; 3]; n + 1],
            sens: vec![[0.0; 15]; n],
            gn_basis: vec![FreeBasis::default(); n],
            gn_gain: vec![[[0.0; 5]; 2]; n],
            gn_ff: vec![[0.0; 2]; n],
            sol: vec![[0.0; 2]; n],
            sol_states: vec![[0.0; 3]; n + 1],
            has_solution: false,
            solves: 0,
            lip: 0.0,
            work: SolveWork::default(),
            newton: true,
            rti_newton: false,
            predictor_ok: false,
        })
    }

    /// The settings.
    pub fn settings(&self) -> &LnmpcSettings {
        &self.settings
    }

    /// Horizon length N.
    pub fn horizon(&self) -> usize {
        self.obj.n
    }

    /// Forget the previous solution (next [`InitialGuess::Shifted`] is a cold start).
    pub fn reset(&mut self) {
        self.has_solution = false;
        self.predictor_ok = false;
        self.solves = 0;
        self.lip = 0.0;
        self.mem_len = 0;
    }

    /// The input sequence of the last solve (N inputs `[u, r]`).
    pub fn inputs(&self) -> &[[f64; 2]] {
        &self.sol
    }

    /// The predicted error trajectory `χ_0 … χ_N` of the last solve.
    pub fn predicted_states(&self) -> &[[f64; 3]] {
        &self.sol_states
    }

    /// Whether a previous solution exists (for warm starts).
    pub fn has_solution(&self) -> bool {
        self.has_solution
    }

    /// First-order stationarity of the last solution (KKT residual): `‖P_T(−∇J(U))‖∞`, the negative
    /// gradient projected on the tangent cone `T` of the feasible set at the returned inputs `U`
    /// (units of J per unit input). It is zero exactly at a KKT point, whatever step size the solver
    /// used — unlike the fixed-point residual `‖U − Π(U − γ∇J)‖/γ`, which is non-increasing in γ and
    /// so can be small at a non-stationary point for a large γ. Per stage, `T` is cut out by the
    /// active bounds (an input within 1e-12 of a bound) and, at stage 0, by the CLF line when
    /// `a·v₀ ≥ b − 1e-9·(1 + |b|)`; the projection on a 2-D polyhedral cone is exact (the point itself,
    /// its projection on one constraint line, or the apex, whichever is in the cone and nearest).
    /// Costs one gradient evaluation; for tests and tools, not called by [`Self::solve`].
    pub fn kkt_residual(&mut self, prob: &OcpProblem<'_>) -> f64 {
        let n = self.obj.n;
        for k in 0..n {
            self.u_new[2 * k] = self.sol[k][0];
            self.u_new[2 * k + 1] = self.sol[k][1];
        }
        self.obj.cost_grad(
            &self.u_new,
            prob,
            &mut self.states,
            &mut self.sens,
            &mut self.grad_new,
        );
        let (bx_all, bx0) = (prob.params.input_box, self.obj.stage0_box(prob));
        let half = self.obj.clf_halfplane(prob);
        let mut worst = 0.0f64;
        for k in 0..n {
            let bx = if k == 0 { &bx0 } else { &bx_all };
            let v = self.sol[k];
            let tol = |x: f64| 1e-12 * (1.0 + x.abs());
            let mut normals: [[f64; 2]; 3] = [[0.0; 2]; 3];
            let mut m = 0;
            let mut push = |nv: [f64; 2]| {
                normals[m] = nv;
                m += 1;
            };
            if v[0] >= bx.u_max - tol(bx.u_max) {
                push([1.0, 0.0]);
            } else if v[0] <= bx.u_min + tol(bx.u_min) {
                push([-1.0, 0.0]);
            }
            if v[1] >= bx.r_max - tol(bx.r_max) {
                push([0.0, 1.0]);
            } else if v[1] <= bx.r_min + tol(bx.r_min) {
                push([0.0, -1.0]);
            }
            if k == 0 && self.obj.clf != ClfMode::Off {
                let (a, b) = half;
                if a != [0.0; 2] && a[0] * v[0] + a[1] * v[1] >= b - 1e-9 * (1.0 + b.abs()) {
                    push(a);
                }
            }
            let p = [-self.grad_new[2 * k], -self.grad_new[2 * k + 1]];
            let normals = &normals[..m];
            let inside = |d: [f64; 2]| {
                normals
                    .iter()
                    .all(|nv| nv[0] * d[0] + nv[1] * d[1] <= 1e-14)
            };
            let mut best = [0.0, 0.0];
            let mut best_dist = p[0].hypot(p[1]);
            let mut consider = |c: [f64; 2]| {
                let dist = (p[0] - c[0]).hypot(p[1] - c[1]);
                if inside(c) && dist < best_dist {
                    best = c;
                    best_dist = dist;
                }
            };
            consider(p);
            for nv in normals {
                let nn = nv[0] * nv[0] + nv[1] * nv[1];
                let t = (nv[0] * p[0] + nv[1] * p[1]) / nn;
                consider([p[0] - t * nv[0], p[1] - t * nv[1]]);
            }
            worst = worst.max(best[0].abs().max(best[1].abs()));
        }
        worst
    }

    /// The objective `J` of the settings' problem at a given input sequence (for tests and tools).
    pub fn objective(&mut self, prob: &OcpProblem<'_>, inputs: &[[f64; 2]]) -> f64 {
        for (k, v) in inputs.iter().enumerate().take(self.obj.n) {
            self.u_new[2 * k] = v[0];
            self.u_new[2 * k + 1] = v[1];
        }
        self.obj.cost(&self.u_new, prob, &mut self.states)
    }

    /// Π onto stage 0's feasible set: its box `bx0` ∩ the CLF half-plane `half` (the box alone with
    /// `clf = off`).
    fn project_first(&self, v: [f64; 2], bx0: &InputBox, half: ([f64; 2], f64)) -> [f64; 2] {
        if self.obj.clf == ClfMode::Off {
            let (a, b) = bx0.clip(v[0], v[1]);
            [a, b]
        } else {
            project_stage0(v, half.0, half.1, bx0)
        }
    }

    fn project(&self, v: &mut [f64], prob: &OcpProblem<'_>, half: ([f64; 2], f64)) {
        let (bx, bx0) = (&prob.params.input_box, self.obj.stage0_box(prob));
        let w0 = self.project_first([v[0], v[1]], &bx0, half);
        v[0] = w0[0];
        v[1] = w0[1];
        for k in 1..self.obj.n {
            let (a, b) = bx.clip(v[2 * k], v[2 * k + 1]);
            v[2 * k] = a;
            v[2 * k + 1] = b;
        }
    }

    /// `ubar = Π(u − γ g)`, `r = u − ubar`, and the sums of `r` every use of it needs (`FbSums`), in
    /// the same pass.
    #[allow(clippy::too_many_arguments)] // all borrowed buffers of one step; a struct would only rename them
    fn forward_backward(
        &self,
        u: &[f64],
        g: &[f64],
        gamma: f64,
        ubar: &mut [f64],
        r: &mut [f64],
        prob: &OcpProblem<'_>,
        half: ([f64; 2], f64),
    ) -> FbSums {
        for i in 0..u.len() {
            ubar[i] = u[i] - gamma * g[i];
        }
        self.project(ubar, prob, half);
        let mut sums = FbSums::default();
        for i in 0..u.len() {
            let ri = u[i] - ubar[i];
            r[i] = ri;
            sums.rr += ri * ri;
            sums.gr += g[i] * ri;
            sums.r_max = sums.r_max.max(ri.abs());
        }
        sums
    }

    /// `J`, `∇J`, states and sensitivities at `self.u` (one gradient pass, counted); None if the cost or
    /// the gradient is not finite.
    fn gradient_at_u(&mut self, prob: &OcpProblem<'_>) -> Option<f64> {
        let f = self.obj.cost_grad(
            &self.u,
            prob,
            &mut self.states,
            &mut self.sens,
            &mut self.grad,
        );
        self.work.gradient_passes += 1;
        (f.is_finite() && self.grad.iter().all(|g| g.is_finite())).then_some(f)
    }

    fn lbfgs_direction(&mut self) {
        self.predictor_ok = false;
        let n2 = self.u.len();
        let m = self.rho_mem.len();
        for i in 0..n2 {
            self.d[i] = self.r[i];
        }
        if self.mem_len == 0 {
            for v in self.d.iter_mut() {
                *v = -*v;
            }
            return;
        }
        // Two-loop recursion (Nocedal & Wright 2006, Alg. 7.4), newest pair at mem_head − 1.
        for j in 0..self.mem_len {
            let idx = (self.mem_head + m - 1 - j) % m;
            let s = &self.s_mem[idx * n2..(idx + 1) * n2];
            let y = &self.y_mem[idx * n2..(idx + 1) * n2];
            let a = self.rho_mem[idx] * dot(s, &self.d);
            self.alpha[idx] = a;
            for (di, yi) in self.d.iter_mut().zip(y) {
                *di -= a * yi;
            }
        }
        let newest = (self.mem_head + m - 1) % m;
        let (s, y) = (
            &self.s_mem[newest * n2..(newest + 1) * n2],
            &self.y_mem[newest * n2..(newest + 1) * n2],
        );
        let h0 = dot(s, y) / dot(y, y);
        for v in self.d.iter_mut() {
            *v *= h0;
        }
        for j in (0..self.mem_len).rev() {
            let idx = (self.mem_head + m - 1 - j) % m;
            let s = &self.s_mem[idx * n2..(idx + 1) * n2];
            let y = &self.y_mem[idx * n2..(idx + 1) * n2];
            let b = self.rho_mem[idx] * dot(y, &self.d);
            let a = self.alpha[idx];
            for (di, si) in self.d.iter_mut().zip(s) {
                *di += (a - b) * si;
            }
        }
        for v in self.d.iter_mut() {
            *v = -*v;
        }
    }

    /// Lipschitz estimate of ∇J by a small perturbation of `self.u` (OpEn's initialisation); uses
    /// `self.grad` at `self.u`.
    fn estimate_lipschitz(&mut self, prob: &OcpProblem<'_>) -> f64 {
        let n2 = self.u.len();
        let mut hh = 0.0;
        for i in 0..n2 {
            let h = (1e-6 * self.u[i].abs()).max(1e-6);
            self.u_new[i] = self.u[i] + h;
            hh += h * h;
        }
        self.obj.cost_grad(
            &self.u_new,
            prob,
            &mut self.states,
            &mut self.sens,
            &mut self.grad_new,
        );
        self.work.gradient_passes += 1;
        let mut dg = 0.0;
        for i in 0..n2 {
            dg += (self.grad_new[i] - self.grad[i]).powi(2);
        }
        let lip = (dg / hh).sqrt().clamp(1e-6, 1e12);
        if lip.is_finite() {
            lip
        } else {
            1.0
        }
    }

    /// Warm start of the quasi-Newton memory: shift every stored pair by one stage, as the inputs are
    /// shifted (the last stage's entries become 0), and drop pairs that lose their curvature. The
    /// problem changes little between guidance steps near the path, so the previous curvature is a far
    /// better start than none; the envelope line search keeps convergence whatever the pairs are.
    fn shift_memory(&mut self) {
        let n2 = self.u.len();
        let m = self.rho_mem.len();
        for j in 0..self.mem_len {
            let idx = (self.mem_head + m - 1 - j) % m;
            let (mut sy, mut ss) = (0.0, 0.0);
            for i in 0..n2 {
                let (sv, yv) = if i + 2 < n2 {
                    (self.s_mem[idx * n2 + i + 2], self.y_mem[idx * n2 + i + 2])
                } else {
                    (0.0, 0.0)
                };
                self.s_mem[idx * n2 + i] = sv;
                self.y_mem[idx * n2 + i] = yv;
                sy += sv * yv;
                ss += sv * sv;
            }
            if !(sy > 1e-12 * ss && ss > 0.0) {
                // A pair lost its curvature: start the memory afresh (rare).
                self.mem_len = 0;
                self.mem_head = 0;
                return;
            }
            self.rho_mem[idx] = 1.0 / sy;
        }
    }

    /// Store the pair `s = u_new − u`, `y = r_new − r` if it has enough curvature.
    fn lbfgs_push(&mut self) {
        let n2 = self.u.len();
        let m = self.rho_mem.len();
        let (mut sy, mut ss, mut yy) = (0.0, 0.0, 0.0);
        for i in 0..n2 {
            let s = self.u_new[i] - self.u[i];
            let y = self.r_new[i] - self.r[i];
            sy += s * y;
            ss += s * s;
            yy += y * y;
        }
        // Curvature test of the cautious BFGS (Li & Fukushima 2001) with a tiny threshold.
        if !(sy > 1e-12 * ss && ss > 0.0 && yy > 0.0 && sy.is_finite()) {
            return;
        }
        let idx = self.mem_head;
        for i in 0..n2 {
            self.s_mem[idx * n2 + i] = self.u_new[i] - self.u[i];
            self.y_mem[idx * n2 + i] = self.r_new[i] - self.r[i];
        }
        self.rho_mem[idx] = 1.0 / sy;
        self.mem_head = (self.mem_head + 1) % m;
        self.mem_len = (self.mem_len + 1).min(m);
    }

    /// First-order correction of the shifted warm start (`self.u`) for the measured initial state
    /// (the "tangential predictor" of real-time iteration schemes): the state the last solve
    /// predicted for now, `χ₁`, differs from the measured `χ̂` (model error, the current), and the
    /// last Riccati recursion's feedback `δv_k = Z_k K_k δz_k` of the previous horizon, rolled out
    /// with its linearised dynamics from `δz₁ = [χ̂ − χ₁, v₋₁ − v₀]`, is the change of the solution
    /// to first order (for the active set of the last solve). Costs O(N) flops, no pass.
    fn tangential_predictor(&mut self, prob: &OcpProblem<'_>) {
        let n = self.obj.n;
        let pred = self.sol_states[1.min(n)];
        let mut dz = [0.0; 5];
        for i in 0..3 {
            dz[i] = prob.chi0[i] - pred[i];
        }
        if let Some(pv) = prob.prev_inputs.first() {
            dz[3] = pv[0] - self.sol[0][0];
            dz[4] = pv[1] - self.sol[0][1];
        }
        if !dz.iter().all(|v| v.is_finite()) {
            return;
        }
        let mut dv = [0.0; 2];
        for k in 0..n.saturating_sub(1) {
            let j = k + 1;
            dv = self.gn_basis[j].feedback(&self.gn_gain[j], [0.0; 2], &dz);
            self.u[2 * k] += dv[0];
            self.u[2 * k + 1] += dv[1];
            dz = propagate_tangent(&self.sens[j], dz, dv);
        }
        // The repeated last input moves with the one before it.
        if n >= 2 {
            self.u[2 * (n - 1)] += dv[0];
            self.u[2 * (n - 1) + 1] += dv[1];
        }
    }

    fn initial_guess(
        &mut self,
        prob: &OcpProblem<'_>,
        guess: InitialGuess<'_>,
    ) -> Result<(), OcpError> {
        let n = self.obj.n;
        match guess {
            InitialGuess::Shifted if self.has_solution => {
                for k in 0..n {
                    let v = self.sol[(k + 1).min(n - 1)];
                    self.u[2 * k] = v[0];
                    self.u[2 * k + 1] = v[1];
                }
                if self.predictor_ok {
                    self.tangential_predictor(prob);
                }
            }
            InitialGuess::Given(g) => {
                if g.len() != n || !g.iter().all(|v| v[0].is_finite() && v[1].is_finite()) {
                    return Err(OcpError::BadGuess {
                        expected: n,
                        got: g.len(),
                    });
                }
                for (k, v) in g.iter().enumerate() {
                    self.u[2 * k] = v[0];
                    self.u[2 * k + 1] = v[1];
                }
            }
            InitialGuess::Steady | InitialGuess::Zero => {
                let bx = &prob.params.input_box;
                for k in 0..n {
                    let v = if matches!(guess, InitialGuess::Steady) {
                        [prob.params.ud, prob.psid_dot[k]]
                    } else {
                        [0.0, 0.0]
                    };
                    let (u, r) = bx.clip(v[0], v[1]);
                    self.u[2 * k] = u;
                    self.u[2 * k + 1] = r;
                }
            }
            _ => {
                let p = &prob.params;
                let mut chi = prob.chi0;
                for k in 0..n {
                    let (uh, rh) =
                        p.gains
                            .clipped(chi[0], chi[1], chi[2], p.ud, p.ex, &p.input_box);
                    self.u[2 * k] = uh;
                    self.u[2 * k + 1] = rh;
                    chi = stage_map(&chi, [uh, rh], prob.psid_dot[k], self.obj.dt, p);
                }
            }
        }
        Ok(())
    }

    /// Solve the OCP `prob` from `guess`. Errors only for bad input; the outcome's
    /// [`SolveOutcome::status`] says how the solve went. Does not allocate.
    pub fn solve(
        &mut self,
        prob: &OcpProblem<'_>,
        guess: InitialGuess<'_>,
    ) -> Result<SolveOutcome, OcpError> {
        let t0 = Instant::now();
        let n = self.obj.n;
        prob.check(n)?;
        let warm = matches!(guess, InitialGuess::Shifted) && self.has_solution;
        let cold = matches!(guess, InitialGuess::Cold);
        self.solves += 1;
        let half = self.obj.clf_halfplane(prob);
        self.work = SolveWork::default();
        let outcome = if cold {
            self.cold_solve(prob, half, t0)?
        } else {
            self.initial_guess(prob, guess)?;
            self.predictor_ok = false;
            self.panoc(prob, half, t0, warm)
        };
        let (status, iterations, residual, known) = outcome;
        // Publish the solution ubar (feasible by construction) and its predicted states: from the
        // solve's last Lipschitz check when it ended there (`states_bar` at `ubar`), else one pass.
        let cost = match known {
            Some(c) => {
                self.states.copy_from_slice(&self.states_bar);
                c
            }
            None => {
                self.work.cost_passes += 1;
                self.obj.cost(&self.ubar, prob, &mut self.states)
            }
        };
        for k in 0..n {
            self.sol[k] = [self.ubar[2 * k], self.ubar[2 * k + 1]];
        }
        self.sol_states.copy_from_slice(&self.states);
        let finite = cost.is_finite() && self.ubar.iter().all(|v| v.is_finite());
        let mut status = if finite {
            status
        } else {
            SolverStatus::NumericalFailure
        };
        self.has_solution = status != SolverStatus::NumericalFailure;
        let mut first = self.sol[0];
        let clf_active = self.obj.clf != ClfMode::Off && {
            // g = a·v₀ − b of this formulation's stage-0 half-plane (the paper's: Eq. 39e).
            let g = half.0[0] * first[0] + half.0[1] * first[1] - half.1;
            let scale = prob.chi0[0].abs() + prob.chi0[1].abs();
            scale > 0.0 && g >= -1e-9 * scale
        };
        // Test hook (FaultInjection docs).
        let s = &self.settings;
        if s.fault != FaultInjection::None && self.solves.is_multiple_of(s.fault_every as u64) {
            match s.fault {
                FaultInjection::NumericalFailure => status = SolverStatus::NumericalFailure,
                FaultInjection::TimeOut => status = SolverStatus::TimeOut,
                FaultInjection::NanOutput => first = [f64::NAN, f64::NAN],
                FaultInjection::None => {}
            }
        }
        Ok(SolveOutcome {
            status,
            iterations,
            cost,
            solve_time_us: t0.elapsed().as_secs_f64() * 1e6,
            clf_active,
            first_input: first,
            residual,
            gradient_evaluations: self.work.gradient_passes,
            work: self.work,
        })
    }

    /// [`InitialGuess::Cold`]: the auxiliary start, and where its solution stops ([`Self::stops`]) or
    /// failed, the steady and zero starts too, the lowest-cost solution kept (in `best_u`, then
    /// `ubar`), the work summed. Returns what [`Self::panoc`] returns; the cost is known only when
    /// the auxiliary start alone decided (no publication pass then).
    fn cold_solve(
        &mut self,
        prob: &OcpProblem<'_>,
        half: ([f64; 2], f64),
        t0: Instant,
    ) -> Result<(SolverStatus, u32, f64, Option<f64>), OcpError> {
        let mut best: Option<(f64, SolverStatus, f64)> = None;
        let mut its = 0u32;
        for (i, start) in [
            InitialGuess::Auxiliary,
            InitialGuess::Steady,
            InitialGuess::Zero,
        ]
        .into_iter()
        .enumerate()
        {
            self.initial_guess(prob, start)?;
            self.predictor_ok = false;
            let (st, it, res, known) = self.panoc(prob, half, t0, false);
            its += it;
            if i == 0
                && (st == SolverStatus::TimeOut
                    || (st != SolverStatus::NumericalFailure && !self.stops(prob)))
            {
                return Ok((st, it, res, known));
            }
            let c = match known {
                Some(c) => c,
                None => {
                    self.work.cost_passes += 1;
                    self.obj.cost(&self.ubar, prob, &mut self.states)
                }
            };
            let better = match best {
                None => true,
                Some((bc, bst, _)) => {
                    st != SolverStatus::NumericalFailure
                        && c.is_finite()
                        && (c < bc || bst == SolverStatus::NumericalFailure)
                }
            };
            if better {
                best = Some((c, st, res));
                self.best_u.copy_from_slice(&self.ubar);
            }
            if st == SolverStatus::TimeOut {
                break;
            }
        }
        self.ubar.copy_from_slice(&self.best_u);
        let (_, st, res) = best.unwrap_or((f64::NAN, SolverStatus::NumericalFailure, f64::NAN));
        Ok((st, its, res, None))
    }

    /// Whether the solution in `self.ubar` stops the vehicle: some stage `k < N − 1` has its surge
    /// input at the box's lower bound (within 1e-12). That is where the far-from-path local minima
    /// are (`docs/solver.md`, "Far from the path": standing still, the VRP only turns, and turning
    /// either way is a local minimum), so [`InitialGuess::Cold`] tries more starts only then. The last
    /// stage is left out: without a terminal weight its input moves no state in the cost, and the
    /// paper's cost form puts it at the bound nearest zero whatever the state.
    fn stops(&self, prob: &OcpProblem<'_>) -> bool {
        let u_min = prob.params.input_box.u_min;
        let n = self.obj.n;
        (0..n.saturating_sub(1)).any(|k| self.ubar[2 * k] <= u_min + 1e-12 * (1.0 + u_min.abs()))
    }

    /// The PANOC loop; leaves the answer in `self.ubar`, counts its work in `self.work`. Returns
    /// (status, iterations, residual).
    fn panoc(
        &mut self,
        prob: &OcpProblem<'_>,
        half: ([f64; 2], f64),
        t0: Instant,
        warm: bool,
    ) -> (SolverStatus, u32, f64, Option<f64>) {
        let s = &self.settings;
        let (limit, rti) = match s.mode {
            SolverMode::Converged => (s.max_iterations, false),
            SolverMode::Rti => (s.rti_iterations, true),
        };
        let (tol, budget) = (s.tolerance, s.time_budget_us.unwrap_or(f64::INFINITY));
        // Gauss–Newton directions until they have been cut back by the line search `GN_REJECTS`
        // times in this solve (far from the path, or a chattering active set), then L-BFGS, which
        // carries its pairs from the Gauss–Newton steps.
        let mut use_gn = true;
        let mut gn_rejects = 0u32;
        let carry = warm && s.lbfgs_warm && self.lip > 0.0;
        if carry {
            self.shift_memory();
        } else {
            self.mem_len = 0;
            self.mem_head = 0;
        }

        // Start from a feasible point.
        let mut u = std::mem::take(&mut self.u);
        self.project(&mut u, prob, half);
        self.u = u;
        let Some(mut f_u) = self.gradient_at_u(prob) else {
            self.ubar.copy_from_slice(&self.u);
            return (SolverStatus::NumericalFailure, 0, f64::NAN, None);
        };
        let n2 = self.u.len();
        // A warm start keeps the step size of the previous solve (the problem changes little from
        // one guidance step to the next; the check below still doubles L where it must): no
        // estimation pass, and no halving pass in nearly every solve (`docs/solver.md`).
        let mut lip = if warm && self.lip > 0.0 {
            self.lip
        } else {
            self.estimate_lipschitz(prob)
        };
        let mut gamma = 0.95 / lip;
        if rti {
            self.lip = lip;
            return self.rti_iterations(prob, half, gamma, limit, f_u);
        }

        let mut ubar = std::mem::take(&mut self.ubar);
        let mut r = std::mem::take(&mut self.r);
        // ‖r‖², ∇Jᵀr and ‖r‖∞ of the current (u, r): from the pass that made r, for the Lipschitz
        // check, the termination test and the envelope alike.
        let mut sums =
            self.forward_backward(&self.u, &self.grad, gamma, &mut ubar, &mut r, prob, half);
        self.ubar = ubar;
        self.r = r;

        let mut it = 0u32;
        loop {
            // 1. Lipschitz check at ubar: J(ū) ≤ J(u) − ∇Jᵀr + L/2‖r‖².
            let f_bar = loop {
                let f_bar = self.obj.cost(&self.ubar, prob, &mut self.states_bar);
                self.work.cost_passes += 1;
                let (rr, gr) = (sums.rr, sums.gr);
                if !f_bar.is_finite() {
                    return (SolverStatus::NumericalFailure, it, f64::NAN, None);
                }
                if f_bar <= f_u - gr + 0.5 * lip * rr + 1e-12 * f_u.abs()
                    || self.work.step_halvings >= MAX_HALVINGS
                {
                    self.lip = lip;
                    break f_bar;
                }
                if t0.elapsed().as_secs_f64() * 1e6 > budget {
                    // Out of time in the check: `ū` is feasible and `f_bar` is its cost.
                    self.lip = lip;
                    let res = sums.r_max / gamma;
                    return (SolverStatus::TimeOut, it, res, Some(f_bar));
                }
                lip *= 2.0;
                gamma *= 0.5;
                self.work.step_halvings += 1;
                self.mem_len = 0;
                self.mem_head = 0;
                let mut ubar = std::mem::take(&mut self.ubar);
                let mut r = std::mem::take(&mut self.r);
                sums = self
                    .forward_backward(&self.u, &self.grad, gamma, &mut ubar, &mut r, prob, half);
                self.ubar = ubar;
                self.r = r;
            };
            // 2. Termination. `ū` is what a solve returns, and `f_bar`, `states_bar` are its cost and
            //    predicted states: the publication needs no further pass.
            let res = sums.r_max / gamma;
            if !res.is_finite() {
                return (SolverStatus::NumericalFailure, it, res, None);
            }
            if res <= tol {
                return (SolverStatus::Converged, it, res, Some(f_bar));
            }
            if it >= limit {
                return (SolverStatus::MaxIterations, it, res, Some(f_bar));
            }
            let over_budget = || t0.elapsed().as_secs_f64() * 1e6 > budget;
            if over_budget() {
                return (SolverStatus::TimeOut, it, res, Some(f_bar));
            }
            let gn_step = use_gn && self.gn_direction(prob, half, gamma).is_some();
            if use_gn {
                self.work.gn_directions += 1;
            }
            if !gn_step {
                self.lbfgs_direction();
                self.work.lbfgs_directions += 1;
            } else {
                // The step to Π(u + d) (in `u_new` from the direction's sweep): inputs the
                // Gauss–Newton step would push through a bound stop on it (still a PANOC direction;
                // fewer cut-backs where the active set changes).
                for ((di, ti), ui) in self.d.iter_mut().zip(&self.u_new).zip(&self.u) {
                    *di = ti - ui;
                }
            }
            let rr = sums.rr;
            let phi = f_u - sums.gr + rr / (2.0 * gamma);
            let sigma = 0.5 * (1.0 - gamma * lip) / (2.0 * gamma);
            let mut tau = 1.0;
            let (f_new, sums_new) = loop {
                for i in 0..n2 {
                    self.u_new[i] = if tau == 0.0 {
                        self.ubar[i]
                    } else {
                        self.u[i] - (1.0 - tau) * self.r[i] + tau * self.d[i]
                    };
                }
                let f_new = self.obj.cost_grad(
                    &self.u_new,
                    prob,
                    &mut self.states,
                    &mut self.sens,
                    &mut self.grad_new,
                );
                self.work.gradient_passes += 1;
                let mut ubar_new = std::mem::take(&mut self.ubar_new);
                let mut r_new = std::mem::take(&mut self.r_new);
                let s_new = self.forward_backward(
                    &self.u_new,
                    &self.grad_new,
                    gamma,
                    &mut ubar_new,
                    &mut r_new,
                    prob,
                    half,
                );
                self.ubar_new = ubar_new;
                self.r_new = r_new;
                let phi_new = f_new - s_new.gr + s_new.rr / (2.0 * gamma);
                if tau == 0.0 || (phi_new.is_finite() && phi_new <= phi - sigma * rr) {
                    break (f_new, s_new);
                }
                if over_budget() {
                    // `ū`, `f_bar` and `states_bar` are still those of the current iterate.
                    let res = sums.r_max / gamma;
                    return (SolverStatus::TimeOut, it, res, Some(f_bar));
                }
                tau = if tau > TAU_MIN { 0.5 * tau } else { 0.0 };
            };
            if !f_new.is_finite() {
                return (SolverStatus::NumericalFailure, it, f64::NAN, None);
            }
            if gn_step && tau < 1.0 {
                gn_rejects += 1;
                self.work.gn_cutbacks += 1;
                if gn_rejects >= GN_REJECTS {
                    use_gn = false;
                }
            }
            self.lbfgs_push();
            std::mem::swap(&mut self.u, &mut self.u_new);
            std::mem::swap(&mut self.grad, &mut self.grad_new);
            std::mem::swap(&mut self.ubar, &mut self.ubar_new);
            std::mem::swap(&mut self.r, &mut self.r_new);
            f_u = f_new;
            sums = sums_new;
            it += 1;
        }
    }

    /// `rti` mode: `iterations` Gauss–Newton steps from the warm start `self.u` (projected, with
    /// `f_u = J(u)` and `self.grad`, `self.sens`, `self.states` at it), each `u ← Π(u + τ d)` with
    /// the Gauss–Newton direction `d` of [`Self::gn_direction`] (the projected-gradient step
    /// `d = −R(u)` if its subproblem fails). `τ = 1` unless the cost test
    /// `J(Π(u + τd)) ≤ J(u) + 10⁻⁴ ∇J(u)ᵀ(Π(u + τd) − u)` fails, then `τ = ½, ¼, ⅛` and at last 0 (the
    /// iterate stays). The test costs nothing when it passes at `τ = 1` on the last iteration: its
    /// cost pass is the one that publishes the result. No Lipschitz check, no convergence test: per
    /// iteration one Riccati recursion and one cost pass (and one gradient pass before every
    /// iteration but the first, which is the caller's). Every iterate is feasible by the
    /// projection. Leaves the answer in `self.ubar`, its states in `states_bar`. Returns (status
    /// `MaxIterations`, iterations, `‖R‖∞/γ` at the last linearisation point, `J` of the answer).
    fn rti_iterations(
        &mut self,
        prob: &OcpProblem<'_>,
        half: ([f64; 2], f64),
        gamma: f64,
        iterations: u32,
        mut f_u: f64,
    ) -> (SolverStatus, u32, f64, Option<f64>) {
        let n2 = self.u.len();
        let mut res = f64::NAN;
        let mut f_last = None;
        for it in 0..iterations {
            if it > 0 {
                let Some(f) = self.gradient_at_u(prob) else {
                    return (SolverStatus::NumericalFailure, it, f64::NAN, None);
                };
                f_u = f;
            }
            let mut ubar = std::mem::take(&mut self.ubar);
            let mut r = std::mem::take(&mut self.r);
            let sums =
                self.forward_backward(&self.u, &self.grad, gamma, &mut ubar, &mut r, prob, half);
            self.ubar = ubar;
            self.r = r;
            res = sums.r_max / gamma;
            self.work.gn_directions += 1;
            // The full step Π(u + d) and its slope come with the direction (in `u_new`).
            let mut full = self.gn_direction_with(prob, half, gamma, self.rti_newton);
            if full.is_none() {
                for i in 0..n2 {
                    self.d[i] = -self.r[i];
                }
            }
            let mut tau = 1.0;
            let mut t = std::mem::take(&mut self.u_new);
            let f_t = loop {
                if tau == 0.0 {
                    // The iterate stays: its cost and states are known.
                    t.copy_from_slice(&self.u);
                    self.states_bar.copy_from_slice(&self.states);
                    break f_u;
                }
                let slope = match full.take() {
                    Some(slope) => slope,
                    None => {
                        for ((ti, ui), di) in t.iter_mut().zip(&self.u).zip(&self.d) {
                            *ti = ui + tau * di;
                        }
                        self.project(&mut t, prob, half);
                        (0..n2).map(|i| self.grad[i] * (t[i] - self.u[i])).sum()
                    }
                };
                let f_t = self.obj.cost(&t, prob, &mut self.states_bar);
                self.work.cost_passes += 1;
                if f_t.is_finite() && f_t <= f_u + 1e-4 * slope {
                    break f_t;
                }
                tau = if tau > TAU_MIN { 0.5 * tau } else { 0.0 };
            };
            if !f_t.is_finite() {
                self.u_new = t;
                return (SolverStatus::NumericalFailure, it, f64::NAN, None);
            }
            f_last = Some(f_t);
            self.u_new = std::mem::replace(&mut self.u, t);
        }
        self.ubar.copy_from_slice(&self.u);
        (SolverStatus::MaxIterations, iterations, res, f_last)
    }
}

/// The sums of the fixed-point residual `r = u − Π(u − γ∇J)` that the iteration uses, accumulated
/// while `r` is formed (`LnmpcSolver::forward_backward`) in index order (so they equal the separate
/// dot products): `‖r‖²`, `∇Jᵀr`, `‖r‖∞`.
#[derive(Debug, Clone, Copy, Default)]
struct FbSums {
    rr: f64,
    gr: f64,
    r_max: f64,
}

/// The free directions of one stage's input step in the Gauss–Newton subproblem: `m` columns of `z`
/// (unit vectors in `(u, r)`), `m ∈ {0, 1, 2}`.
#[derive(Debug, Clone, Copy, Default)]
struct FreeBasis {
    m: usize,
    z: [[f64; 2]; 2],
}

impl FreeBasis {
    /// `Z (K δz + k)`: the free part of a stage's input step under the feedback `w = K δz + k` of
    /// the Riccati recursion (`m = 2` is the identity basis). The previous-input components of `δz`
    /// enter the sums first: they are known a stage earlier than the state's, so in the forward
    /// sweep each stage waits for three products only.
    #[inline]
    fn feedback(&self, kg: &[[f64; 5]; 2], kf: [f64; 2], dz: &[f64; 5]) -> [f64; 2] {
        let w = |c: usize| {
            let k = &kg[c];
            (kf[c] + k[3] * dz[3] + k[4] * dz[4] + k[0] * dz[0]) + (k[1] * dz[1] + k[2] * dz[2])
        };
        match self.m {
            2 => [w(0), w(1)],
            1 => {
                let w0 = w(0);
                [self.z[0][0] * w0, self.z[0][1] * w0]
            }
            _ => [0.0; 2],
        }
    }
}

impl LnmpcSolver {
    /// Gauss–Newton direction on the inputs the projection leaves free (Pas, Themelis & Patrinos
    /// 2022, "Gauss–Newton meets PANOC", a structured PANOC direction): `u + d = ū + Z w`, i.e. the
    /// inputs the projection `ū = Π(u − γ∇J)` put on a bound (or, at stage 0, on the CLF line) stay
    /// where `ū` put them, and the free ones minimise the Gauss–Newton model of `J` around `u`,
    ///
    /// ```text
    /// min Σ_k ½‖χ_k + δχ_k‖²_{2δQ} + ½‖v_k + δv_k − v_ref,k‖²_{2δR} + ½‖χ_N + δχ_N‖²_{2P}
    /// s.t. δχ_{k+1} = A_k δχ_k + B_k δv_k,  δχ_0 = 0,  δv_k = (ū_k − u_k) + Z_k w_k,
    /// ```
    ///
    /// (plus the Gauss–Newton term `2δρ ∇g ∇gᵀ` of the softened CLF with `clf = all`), by one
    /// Riccati recursion, O(N) with nx = 3, nu ≤ 2. `A_k`, `B_k` are the RK4 sensitivities of the
    /// last `cost_grad` at `u` (`self.sens`, `self.states`). Near the solution the active set is
    /// that of the solution and this is a (semismooth) Gauss–Newton step for `R(u) = 0`, so PANOC's
    /// line search accepts `τ = 1` and converges in a few iterations; where it is a poor direction
    /// (far from the path, where the bilinear terms matter) the FBE line search falls back towards
    /// the projected-gradient step, so global convergence is that of PANOC. The sweep that forms `d`
    /// also writes the projected full step `Π(u + d)` into `u_new` (both modes step there first) and
    /// returns its slope `∇J(u)ᵀ(Π(u + d) − u)`; None (and the caller uses L-BFGS or the
    /// projected-gradient step) on a non-finite or singular subproblem.
    // Indexed loops over 3×3 / 2×3 arrays read like the matrix algebra they implement.
    #[allow(clippy::needless_range_loop)]
    fn gn_direction(
        &mut self,
        prob: &OcpProblem<'_>,
        half: ([f64; 2], f64),
        gamma: f64,
    ) -> Option<f64> {
        self.gn_direction_with(prob, half, gamma, self.newton)
    }

    /// [`Self::gn_direction`] with (`newton`) or without the second-order term of the dynamics.
    #[allow(clippy::needless_range_loop)]
    fn gn_direction_with(
        &mut self,
        prob: &OcpProblem<'_>,
        half: ([f64; 2], f64),
        gamma: f64,
        newton: bool,
    ) -> Option<f64> {
        let n = self.obj.n;
        let o = self.obj;
        let p = &prob.params;
        let (bx_all, bx0) = (p.input_box, o.stage0_box(prob));
        self.predictor_ok = false;
        // 1. Free subspace of each stage, as the projection in `forward_backward` decided it.
        for k in 0..n {
            let bx = if k == 0 { &bx0 } else { &bx_all };
            let (ub, rb) = (self.ubar[2 * k], self.ubar[2 * k + 1]);
            let fu = ub > bx.u_min && ub < bx.u_max;
            let fr = rb > bx.r_min && rb < bx.r_max;
            let mut fb = FreeBasis::default();
            if fu {
                fb.z[fb.m] = [1.0, 0.0];
                fb.m += 1;
            }
            if fr {
                fb.z[fb.m] = [0.0, 1.0];
                fb.m += 1;
            }
            if k == 0 && o.clf != ClfMode::Off {
                // Same test as `project_stage0`: the projection lies on the CLF line iff the
                // box-clipped point violates the half-plane; then only the line direction is free
                // (none at a vertex of line ∩ box).
                let (a, b) = half;
                let aa = a[0] * a[0] + a[1] * a[1];
                let v0 = [
                    self.u[0] - gamma * self.grad[0],
                    self.u[1] - gamma * self.grad[1],
                ];
                let (cu, cr) = bx.clip(v0[0], v0[1]);
                if aa > 0.0 && a[0] * cu + a[1] * cr > b {
                    fb = FreeBasis::default();
                    if !clamped_to_a_vertex(v0, a, b, bx) {
                        let na = aa.sqrt();
                        fb.z[0] = [-a[1] / na, a[0] / na];
                        fb.m = 1;
                    }
                }
            }
            self.gn_basis[k] = fb;
        }
        // 2. Backward Riccati recursion (`riccati_backward`): with the structured second-order
        //    term of the dynamics (Newton) unless that makes a stage's reduced Hessian indefinite,
        //    then the plain Gauss–Newton model.
        // Newton first; the Gauss–Newton model only if that fails (order matters: both fill the gains).
        let newton_ok = newton && self.riccati_backward::<true>(prob);
        if !newton_ok && !self.riccati_backward::<false>(prob) {
            return None;
        }
        // 3. Forward pass: δz_0 = 0, δv_k = c_k + Z_k (K_k δz_k + k_k), δz_{k+1} = [A δχ + B δv, δv];
        //    with it the projected full step t = Π(u + d) and ∇Jᵀ(t − u) (summed in index order).
        let mut dz = [0.0; 5];
        let mut slope = 0.0;
        for k in 0..n {
            let fw = self.gn_basis[k].feedback(&self.gn_gain[k], self.gn_ff[k], &dz);
            let (u, ub) = (&self.u[2 * k..2 * k + 2], &self.ubar[2 * k..2 * k + 2]);
            let dv = [ub[0] - u[0] + fw[0], ub[1] - u[1] + fw[1]];
            if !(dv[0].is_finite() && dv[1].is_finite()) {
                return None;
            }
            let step = [u[0] + dv[0], u[1] + dv[1]];
            let t = if k == 0 {
                self.project_first(step, &bx0, half)
            } else {
                let (a, b) = bx_all.clip(step[0], step[1]);
                [a, b]
            };
            slope += self.grad[2 * k] * (t[0] - u[0]);
            slope += self.grad[2 * k + 1] * (t[1] - u[1]);
            self.d[2 * k..2 * k + 2].copy_from_slice(&dv);
            self.u_new[2 * k..2 * k + 2].copy_from_slice(&t);
            dz = propagate_tangent(&self.sens[k], dz, dv);
        }
        self.predictor_ok = true;
        Some(slope)
    }

    /// Backward Riccati recursion of the direction subproblem (`gn_direction`) on the reduced inputs
    /// `w_k`, on the state augmented by the previous input, `z_k = [χ_k, v_{k−1}]`, so that the
    /// input-rate term of the smooth formulation, `‖v_k − v_{k−1}‖²_W/δ`, is a stage cost of
    /// `(z_k, v_k)`: `z_{k+1} = [F(χ_k, v_k), v_k]`, `δz_0 = 0` (χ̂ and the applied input are data).
    /// The structure of `z`'s dynamics (the next state does not depend on `v_{k−1}`, the new
    /// `v_{k−1}` is `v_k`) is used block by block: `P = [[Pχχ, Pχp], [Pχpᵀ, Ppp]]`. So is the rest
    /// of the known structure (`docs/solver.md`, "Cost of the direction"): the ψ-row of the stage
    /// map's sensitivities is `[0, 0, 1, 0, −δ]` (ψ̇_e = ψ̇_d − r: `stage_map_sens`), so the products
    /// with its zeros and ones are left out; the symmetric blocks (Qχχ, Qvv, Pχχ, Ppp) are formed by
    /// their upper triangles; and where both inputs are free (Z = I, most stages near the path) the
    /// reduction is a copy, the fixed part needs no substitution and the p-blocks follow from the
    /// gains. The result is the dense form's to rounding (test `structured_recursion_is_the_dense_one`
    /// against that form written out).
    ///
    /// With `NEWTON` the stage Hessian also has the second-order term of the dynamics,
    /// `Σ_i λ_{k+1,i} ∇²F_{k,i}` (λ the adjoint of the rollout at `u`), from the Taylor expansion of
    /// the RK4 map to second order in δ, `F = χ + δ f + δ²/2 f_χ f + O(δ³)` (`stage_lagrangian_hessian`):
    /// the Gauss–Newton model drops exactly this term, which is what makes it converge only linearly
    /// far from the path (large λ, bilinear `r·x_e`, `r·y_e`). Fills `gn_gain`, `gn_ff`; false if a
    /// stage's reduced Hessian is not positive definite or a value is not finite.
    #[allow(clippy::needless_range_loop)] // indexed loops read like the matrix algebra
    fn riccati_backward<const NEWTON: bool>(&mut self, prob: &OcpProblem<'_>) -> bool {
        let n = self.obj.n;
        let o = self.obj;
        let p = &prob.params;
        let h = o.dt;
        let inc_on = o.inc != [0.0; 2];
        // The stage weights 2δQ, 2δR and the rate term's 2W/δ, the same at every stage.
        let wq = [2.0 * h * o.q[0], 2.0 * h * o.q[1], 2.0 * h * o.q[2]];
        let wr = [2.0 * h * o.r[0], 2.0 * h * o.r[1]];
        let wc = [2.0 * o.inc[0] / h, 2.0 * o.inc[1] / h];
        let xn = self.states[n];
        let mut vf = ValueFn {
            xx: [[0.0; 3]; 3],
            xp: [[0.0; 2]; 3],
            pp: [[0.0; 2]; 2],
            x: [0.0; 3],
            p: [0.0; 2],
        };
        for i in 0..3 {
            vf.xx[i][i] = 2.0 * o.p[i];
            vf.x[i] = 2.0 * o.p[i] * xn[i];
        }
        // Adjoint λ_{k+1} of the rollout at u (as in `Objective::cost_grad`), for the Newton term.
        let mut lam = vf.x;
        // (ψ_{k+1}, sin ψ_{k+1}, cos ψ_{k+1}) for the Newton term.
        let mut heading: Option<(f64, f64, f64)> = None;
        for k in (0..n).rev() {
            let s = &self.sens[k];
            debug_assert!(s[10] == 0.0 && s[11] == 0.0 && s[12] == 1.0 && s[13] == 0.0);
            // Rows 0–1 of A and B by column, and B's ψ-row entry ∂ψ⁺/∂r.
            let acol = [[s[0], s[5]], [s[1], s[6]], [s[2], s[7]]];
            let bcol = [[s[3], s[8]], [s[4], s[9]]];
            let b2r = s[14];
            let x = self.states[k];
            let v = [self.u[2 * k], self.u[2 * k + 1]];
            let vr = o.vref(prob.psid_dot[k], p);
            // Stage model: ½[δχ; δp; δv]ᵀ H [·] + [qχ; qp; r]ᵀ[·] with Hpp = diag(c), Hvp = −diag(c).
            let mut hxx = [[0.0; 3]; 3];
            let mut hvx = [[0.0; 3]; 2];
            let mut hvv = [[0.0; 2]; 2];
            let mut qx = [0.0; 3];
            let mut rv = [0.0; 2];
            let mut c = [0.0; 2];
            let mut qp = [0.0; 2];
            for i in 0..3 {
                hxx[i][i] = wq[i];
                qx[i] = wq[i] * x[i];
            }
            for i in 0..2 {
                hvv[i][i] = wr[i];
                rv[i] = wr[i] * (v[i] - vr[i]);
            }
            if inc_on {
                // Input rate v − p with p = v_{k−1}, where that input exists.
                let before = if k >= 1 {
                    Some([self.u[2 * k - 2], self.u[2 * k - 1]])
                } else {
                    prob.prev_inputs.first().copied()
                };
                if let Some(pr) = before {
                    for i in 0..2 {
                        c[i] = wc[i];
                        let d = c[i] * (v[i] - pr[i]);
                        hvv[i][i] += c[i];
                        rv[i] += d;
                        qp[i] = -d;
                    }
                }
            }
            if k >= 1 && o.clf == ClfMode::All {
                let (g, dg) = o.clf_g(&x, v, p);
                if g > 0.0 {
                    let cc = 2.0 * h * o.rho;
                    for i in 0..3 {
                        qx[i] += cc * g * dg[i];
                        for j in 0..3 {
                            hxx[i][j] += cc * dg[i] * dg[j];
                        }
                    }
                    for i in 0..2 {
                        rv[i] += cc * g * dg[3 + i];
                        for j in 0..2 {
                            hvv[i][j] += cc * dg[3 + i] * dg[3 + j];
                        }
                        for j in 0..3 {
                            hvx[i][j] += cc * dg[3 + i] * dg[j];
                        }
                    }
                }
            }
            if NEWTON {
                // sin, cos of ψ_k by rotation from ψ_{k+1}'s (a small angle; libm otherwise).
                let psi = x[2];
                let sc = match heading {
                    Some((pn, sn, cn)) if (psi - pn).abs() <= 0.125 => {
                        let (sd, cd) = small_angle_sin_cos(psi - pn);
                        (sn * cd + cn * sd, cn * cd - sn * sd)
                    }
                    _ => psi.sin_cos(),
                };
                heading = Some((psi, sc.0, sc.1));
                let t = stage_lagrangian_hessian(&x, sc, v, prob.psid_dot[k], h, p, &lam);
                // Its non-zero entries (`stage_lagrangian_hessian`): ψψ, and r with x, y, ψ, u, r.
                hxx[2][2] += t[2][2];
                hvx[1][0] += t[4][0];
                hvx[1][1] += t[4][1];
                hvx[1][2] += t[4][2];
                hvv[0][1] += t[3][4];
                hvv[1][0] += t[4][3];
                hvv[1][1] += t[4][4];
                // λ_k = ∇_χ ℓ_k + A_kᵀ λ_{k+1} for the stage before.
                let mut lam_k = qx;
                for i in 0..3 {
                    lam_k[i] += acol[i][0] * lam[0];
                    lam_k[i] += acol[i][1] * lam[1];
                }
                lam_k[2] += lam[2];
                lam = lam_k;
            }
            let (pxx, pxp, ppp, px, pp) = (vf.xx, vf.xp, vf.pp, vf.x, vf.p);
            // Q-function blocks: PA = Pχχ A, M = Pχχ B + Pχp (A's ψ-row is e₃ᵀ, B's is [0, b2r]).
            let mut pa = [[0.0; 3]; 3];
            let mut m = [[0.0; 2]; 3];
            for i in 0..3 {
                for j in 0..3 {
                    pa[i][j] = pxx[i][0] * acol[j][0] + pxx[i][1] * acol[j][1];
                }
                pa[i][2] += pxx[i][2];
                m[i][0] = pxx[i][0] * bcol[0][0] + pxx[i][1] * bcol[0][1] + pxp[i][0];
                m[i][1] =
                    pxx[i][0] * bcol[1][0] + pxx[i][1] * bcol[1][1] + pxx[i][2] * b2r + pxp[i][1];
            }
            let mut q = StageQ {
                xx: hxx,
                vx: hvx,
                vv: hvv,
                gx: qx,
                gv: rv,
                gp: qp,
                c,
            };
            // Qχχ, Qvv are symmetric: the upper triangles, mirrored.
            for i in 0..3 {
                for j in i..3 {
                    let mut t = acol[i][0] * pa[0][j] + acol[i][1] * pa[1][j];
                    if i == 2 {
                        t += pa[2][j];
                    }
                    q.xx[i][j] += t;
                }
                for j in 0..i {
                    q.xx[i][j] = q.xx[j][i];
                }
                let mut t = acol[i][0] * px[0] + acol[i][1] * px[1];
                if i == 2 {
                    t += px[2];
                }
                q.gx[i] += t;
            }
            for i in 0..2 {
                for j in 0..3 {
                    let mut t = m[0][i] * acol[j][0] + m[1][i] * acol[j][1];
                    if j == 2 {
                        t += m[2][i];
                    }
                    q.vx[i][j] += t;
                }
                for j in i..2 {
                    let mut t = bcol[i][0] * m[0][j] + bcol[i][1] * m[1][j];
                    if i == 1 {
                        t += b2r * m[2][j];
                    }
                    t += pxp[0][i] * bcol[j][0];
                    t += pxp[1][i] * bcol[j][1];
                    if j == 1 {
                        t += pxp[2][i] * b2r;
                    }
                    q.vv[i][j] += t + ppp[i][j];
                }
                let mut t = bcol[i][0] * px[0] + bcol[i][1] * px[1];
                if i == 1 {
                    t += b2r * px[2];
                }
                q.gv[i] += t + pp[i];
            }
            q.vv[1][0] = q.vv[0][1];
            // The fixed part δv = cst + Z w: its effect on the z-linear and v-linear terms. With both
            // inputs free (Z = I) minimising over w is minimising over δv itself: the gains and the
            // value function do not depend on cst, and the feed-forward on w is that on δv less cst.
            let cst = [self.ubar[2 * k] - v[0], self.ubar[2 * k + 1] - v[1]];
            let fb = self.gn_basis[k];
            if fb.m < 2 {
                for i in 0..2 {
                    q.gp[i] -= c[i] * cst[i];
                    q.gv[i] += q.vv[i][0] * cst[0] + q.vv[i][1] * cst[1];
                }
                for j in 0..3 {
                    q.gx[j] += q.vx[0][j] * cst[0] + q.vx[1][j] * cst[1];
                }
            }
            let solved = match fb.m {
                0 => q.solve::<0>(&fb),
                1 => q.solve::<1>(&fb),
                _ => q.solve::<2>(&fb),
            };
            let Some((kg, mut kf, next)) = solved else {
                return false;
            };
            if fb.m == 2 {
                kf[0] -= cst[0];
                kf[1] -= cst[1];
            }
            self.gn_gain[k] = kg;
            self.gn_ff[k] = kf;
            vf = next;
        }
        vf.x.iter().all(|v| v.is_finite())
    }
}

/// The quadratic value function `½δzᵀPδz + pᵀδz` of the direction subproblem at one stage, on
/// `z = [χ, v_prev]`: `P = [[xx, xp], [xpᵀ, pp]]`, `p = [x, p]` (`LnmpcSolver::riccati_backward`).
#[derive(Debug, Clone, Copy)]
struct ValueFn {
    xx: [[f64; 3]; 3],
    xp: [[f64; 2]; 3],
    pp: [[f64; 2]; 2],
    x: [f64; 3],
    p: [f64; 2],
}

/// The Q-function of one stage of the direction subproblem in `(δχ, δp, δv)` with the fixed part of
/// `δv` already substituted in the linear terms: `Qχχ = xx`, `Qvχ = vx`, `Qvv = vv`, `Qχp = 0`,
/// `Qvp = −diag(c)`, `Qpp = diag(c)`; linear terms `gx`, `gp`, `gv`.
#[derive(Debug, Clone, Copy)]
struct StageQ {
    xx: [[f64; 3]; 3],
    vx: [[f64; 3]; 2],
    vv: [[f64; 2]; 2],
    gx: [f64; 3],
    gv: [f64; 2],
    gp: [f64; 2],
    c: [f64; 2],
}

impl StageQ {
    /// Minimise over the `M = fb.m` free directions `w` (`δv = cst + Z w`): the gain `K`, feed-forward
    /// `k` (rows ≥ M zero) and the value function before the stage, `P = Qzz + Qwzᵀ K`,
    /// `p = g_z + Qwzᵀ k` (symmetrised); None if `Qww` is not positive definite. `M = 2` means both
    /// inputs free, whose basis is the identity: the reduction is then a copy.
    #[allow(clippy::needless_range_loop)] // indexed loops read like the matrix algebra
    #[inline(always)] // one call per stage otherwise (measured: 10 % more instructions)
    fn solve<const M: usize>(&self, fb: &FreeBasis) -> Option<([[f64; 5]; 2], [f64; 2], ValueFn)> {
        debug_assert!(M == fb.m && (M < 2 || fb.z == [[1.0, 0.0], [0.0, 1.0]]));
        // Qwz = Zᵀ[Qvχ, Qvp] = [qwx, qwp], Qww = Zᵀ Qvv Z, qw = Zᵀ gv.
        let mut qwx = [[0.0; 3]; 2];
        let mut qwp = [[0.0; 2]; 2];
        let mut qww = [[0.0; 2]; 2];
        let mut qw = [0.0; 2];
        if M == 2 {
            (qwx, qww, qw) = (self.vx, self.vv, self.gv);
        } else if M == 1 {
            let z = fb.z[0];
            for j in 0..3 {
                qwx[0][j] = z[0] * self.vx[0][j] + z[1] * self.vx[1][j];
            }
            qwp[0] = [-z[0] * self.c[0], -z[1] * self.c[1]];
            qw[0] = z[0] * self.gv[0] + z[1] * self.gv[1];
            qww[0][0] = z[0] * (self.vv[0][0] * z[0] + self.vv[0][1] * z[1])
                + z[1] * (self.vv[1][0] * z[0] + self.vv[1][1] * z[1]);
        }
        // K = −Qww⁻¹ Qwz, k = −Qww⁻¹ qw (M ≤ 2: explicit inverse, symmetric).
        let mut inv = [[0.0; 2]; 2];
        match M {
            1 => {
                if !(qww[0][0] > 0.0 && qww[0][0].is_finite()) {
                    return None;
                }
                inv[0][0] = 1.0 / qww[0][0];
            }
            2 => {
                let det = qww[0][0] * qww[1][1] - qww[0][1] * qww[0][1];
                if !(det > 0.0 && qww[0][0] > 0.0 && det.is_finite()) {
                    return None;
                }
                let id = 1.0 / det;
                let off = -qww[0][1] * id;
                inv = [[qww[1][1] * id, off], [off, qww[0][0] * id]];
            }
            _ => {}
        }
        let mut kg = [[0.0; 5]; 2];
        let mut kf = [0.0; 2];
        for cc in 0..M {
            for j in 0..3 {
                let mut t = inv[cc][0] * qwx[0][j];
                for c2 in 1..M {
                    t += inv[cc][c2] * qwx[c2][j];
                }
                kg[cc][j] = -t;
            }
            for j in 0..2 {
                // With Z = I, Qwp = −diag(c): −(Qww⁻¹ Qwp)_{cj} = (Qww⁻¹)_{cj} c_j.
                kg[cc][3 + j] = if M == 2 {
                    inv[cc][j] * self.c[j]
                } else {
                    -(inv[cc][0] * qwp[0][j])
                };
            }
            let mut t = inv[cc][0] * qw[0];
            for c2 in 1..M {
                t += inv[cc][c2] * qw[c2];
            }
            kf[cc] = -t;
        }
        // P = Qzz + Qwzᵀ K (Qχp = 0, Qpp = diag(c)), p = g_z + Qwzᵀ k; the symmetric blocks by their
        // upper triangles. With Z = I the p-blocks simplify (Qwxᵀ Kp = Kχᵀ Qwp, Qww⁻¹ symmetric):
        // Pχp = −Kχᵀ diag(c), Ppp = diag(c) − diag(c) Kp, pp = gp − c ⊙ k.
        let mut v = ValueFn {
            xx: self.xx,
            xp: [[0.0; 2]; 3],
            pp: [[0.0; 2]; 2],
            x: self.gx,
            p: self.gp,
        };
        for cc in 0..M {
            let (r, kr) = (qwx[cc], kg[cc]);
            for i in 0..3 {
                for j in i..3 {
                    v.xx[i][j] += r[i] * kr[j];
                }
                if M < 2 {
                    for j in 0..2 {
                        v.xp[i][j] += r[i] * kr[3 + j];
                    }
                }
                v.x[i] += r[i] * kf[cc];
            }
            if M < 2 {
                for i in 0..2 {
                    for j in i..2 {
                        v.pp[i][j] += qwp[cc][i] * kr[3 + j];
                    }
                    v.p[i] += qwp[cc][i] * kf[cc];
                }
            }
        }
        if M == 2 {
            for i in 0..3 {
                for j in 0..2 {
                    v.xp[i][j] = -kg[j][i] * self.c[j];
                }
            }
            for i in 0..2 {
                for j in i..2 {
                    v.pp[i][j] = -self.c[i] * kg[i][3 + j];
                }
                v.p[i] -= self.c[i] * kf[i];
            }
        }
        for i in 0..2 {
            v.pp[i][i] += self.c[i];
        }
        for i in 1..3 {
            for j in 0..i {
                v.xx[i][j] = v.xx[j][i];
            }
        }
        v.pp[1][0] = v.pp[0][1];
        Some((kg, kf, v))
    }
}

/// One stage of the linearised rollout on the augmented state `z = [χ, v_prev]`: `δz⁺ = [A δχ + B δv, δv]`
/// with `[A | B]` the stage's RK4 sensitivities (3×5, row-major) — how a change of the inputs moves the
/// predicted states, for the Gauss–Newton step and the warm start's tangential predictor alike.
#[inline]
fn propagate_tangent(s: &[f64; 15], dz: [f64; 5], dv: [f64; 2]) -> [f64; 5] {
    let mut nz = [0.0; 5];
    for (i, nzi) in nz.iter_mut().enumerate().take(2) {
        *nzi = s[5 * i] * dz[0]
            + s[5 * i + 1] * dz[1]
            + s[5 * i + 2] * dz[2]
            + s[5 * i + 3] * dv[0]
            + s[5 * i + 4] * dv[1];
    }
    // The ψ-row is [0, 0, 1, 0, −δ] (`stage_map_sens`).
    nz[2] = dz[2] + s[14] * dv[1];
    nz[3] = dv[0];
    nz[4] = dv[1];
    nz
}

/// Whether [`project_stage0`] of `v` onto `box ∩ {a·w ≤ b}`, when it lies on the line `a·w = b`,
/// is a vertex of line ∩ box: the same clamp of the line parameter as there, decided on the
/// parameter rather than on the projected coordinates (which rounding can leave a hair inside the
/// box at a vertex, and a vertex counted as a free line direction makes every Gauss–Newton step
/// leave the box and be cut back).
fn clamped_to_a_vertex(v: [f64; 2], a: [f64; 2], b: f64, bx: &InputBox) -> bool {
    let line = super::ocp::line_in_box(v, a, b, bx);
    line.t <= line.lo || line.t >= line.hi
}

/// The second-order term of the dynamics in the Hessian of the Lagrangian of one stage,
/// `T = Σ_i λ_i ∇²F_i(χ, v)` over `z = (x_e, y_e, ψ_e, u, r)` (5×5, symmetric), for the Newton
/// variant of the direction (`LnmpcSolver::riccati_backward`). `F` is the RK4 map of (36) over `h`
/// with the input held; its Taylor expansion `F = χ + h f + h²/2 g + O(h³)`, `g = f_χ f` (ψ̇_d
/// constant over the stage) gives `T = h Σ λ_i ∇²f_i + h²/2 Σ λ_i ∇²g_i + O(h³)`, with
///
/// ```text
/// f₁ = r y + U_d cos ψ − u        g₁ = r f₂ − U_d sin ψ f₃ = −r² x + 2U_d r sin ψ − E_x r² − U_d ψ̇_d sin ψ
/// f₂ = −r x + U_d sin ψ − E_x r   g₂ = −r f₁ + U_d cos ψ f₃ = −r² y − 2U_d r cos ψ + r u + U_d ψ̇_d cos ψ
/// f₃ = ψ̇_d − r                    g₃ = 0
/// ```
///
/// and their non-zero second derivatives written out below, collected on `c λ₁ + s λ₂` and
/// `s λ₁ − c λ₂` (λ₃ drops out: f₃, g₃ are affine); `(s, c)`
/// are `sin ψ_e`, `cos ψ_e`. The `O(h³)` rest is checked against central differences of the exact RK4
/// sensitivities in the tests.
#[inline]
fn stage_lagrangian_hessian(
    chi: &[f64; 3],
    (s, c): (f64, f64),
    v: [f64; 2],
    psid_dot: f64,
    h: f64,
    p: &OcpParams,
    lam: &[f64; 3],
) -> [[f64; 5]; 5] {
    let (x, y) = (chi[0], chi[1]);
    let (r, w) = (v[1], psid_dot);
    let (ud, ex) = (p.ud, p.ex);
    let (l1, l2) = (lam[0], lam[1]);
    let hh = h * h;
    // The adjoint's x, y part in the heading's frame: every ψ-term is a multiple of one of these.
    let (lc, ls) = (c * l1 + s * l2, s * l1 - c * l2);
    // Indices: 0 x, 1 y, 2 ψ, 3 u, 4 r.
    let psipsi = ud * (0.5 * hh * (w - 2.0 * r) * ls - h * lc);
    let yr = h * l1 - hh * r * l2;
    let xr = -h * l2 - hh * r * l1;
    let psir = hh * ud * lc;
    let ur = 0.5 * hh * l2;
    let rr = -hh * (l1 * (x + ex) + l2 * y);
    let mut t = [[0.0; 5]; 5];
    t[2][2] = psipsi;
    t[1][4] = yr;
    t[4][1] = yr;
    t[0][4] = xr;
    t[4][0] = xr;
    t[2][4] = psir;
    t[4][2] = psir;
    t[3][4] = ur;
    t[4][3] = ur;
    t[4][4] = rr;
    t
}

#[inline]
fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::Rng;
    use nalgebra::{DMatrix, DVector};

    fn inf_norm(a: &[f64]) -> f64 {
        a.iter().fold(0.0, |m, v| m.max(v.abs()))
    }

    #[test]
    fn gauss_newton_direction_matches_a_dense_solve() {
        // With every input strictly inside the box (tiny γ), the direction must be the unconstrained
        // Gauss–Newton step d = −H⁻¹∇J with H = Σ_k J_kᵀ 2δQ J_k + 2δR I + J_Nᵀ 2P J_N (+ the smooth
        // formulation's exact quadratic term Dᵀ(2W/δ)D of the input rates, D the difference operator
        // with v_{−1} = prev fixed; its Q includes the added weight), J_k = ∂χ_k/∂U. Here J_k comes from central differences of the plain RK4 rollout and H is
        // solved densely by Cholesky: independent of the Riccati recursion (and of its augmentation by
        // the previous input) and of the RK4 sensitivities.
        let n = 8;
        let cases = [
            (
                LnmpcSettings {
                    horizon_steps: n,
                    clf: ClfMode::Off,
                    terminal_diag: Some([1.0, 2.0, 3.0]),
                    ..LnmpcSettings::paper()
                },
                vec![],
            ),
            (
                LnmpcSettings {
                    horizon_steps: n,
                    clf: ClfMode::Off,
                    terminal_diag: Some([1.0, 2.0, 3.0]),
                    increment_weight: [0.8, 3.0],
                    added_q_diag: [3.0, 1.0, 0.5],
                    ..LnmpcSettings::default()
                },
                vec![[0.45, 0.03], [0.4, 0.05]],
            ),
            (
                LnmpcSettings {
                    horizon_steps: n,
                    clf: ClfMode::Off,
                    increment_weight: [0.5, 0.2],
                    ..LnmpcSettings::default()
                },
                vec![],
            ),
        ];
        for (settings, prev) in &cases {
            let mut solver = LnmpcSolver::new(settings.clone()).unwrap();
            solver.newton = false; // the Gauss–Newton model is what this test writes out densely
            let psid: Vec<f64> = (0..n).map(|k| 0.0167 + 0.002 * k as f64).collect();
            let prob = OcpProblem {
                chi0: [2.0, -1.5, 0.4],
                psid_dot: &psid,
                params: OcpParams::default(),
                prev_inputs: prev,
            };
            let mut rng = Rng::new(11);
            for k in 0..n {
                solver.u[2 * k] = rng.uniform_in(0.2, 0.8);
                solver.u[2 * k + 1] = rng.uniform_in(-0.1, 0.1);
            }
            let obj = solver.obj;
            obj.cost_grad(
                &solver.u,
                &prob,
                &mut solver.states,
                &mut solver.sens,
                &mut solver.grad,
            );
            let gamma = 1e-8;
            let half = obj.clf_halfplane(&prob);
            let (mut ubar, mut r) = (solver.ubar.clone(), solver.r.clone());
            solver.forward_backward(
                &solver.u,
                &solver.grad,
                gamma,
                &mut ubar,
                &mut r,
                &prob,
                half,
            );
            solver.ubar = ubar;
            solver.r = r;
            assert!(solver.gn_direction(&prob, half, gamma).is_some());
            let d = solver.d.clone();

            let m = 2 * n;
            let mut st_p = vec![[0.0; 3]; n + 1];
            let mut st_m = vec![[0.0; 3]; n + 1];
            let mut jac = vec![DMatrix::<f64>::zeros(3, m); n + 1];
            let h = 1e-6;
            for i in 0..m {
                let mut up = solver.u.clone();
                up[i] += h;
                let mut um = solver.u.clone();
                um[i] -= h;
                obj.cost(&up, &prob, &mut st_p);
                obj.cost(&um, &prob, &mut st_m);
                for k in 0..=n {
                    for row in 0..3 {
                        jac[k][(row, i)] = (st_p[k][row] - st_m[k][row]) / (2.0 * h);
                    }
                }
            }
            let mut hess = DMatrix::<f64>::zeros(m, m);
            for (k, jk) in jac.iter().enumerate() {
                let w = if k < n {
                    [
                        2.0 * obj.dt * obj.q[0],
                        2.0 * obj.dt * obj.q[1],
                        2.0 * obj.dt * obj.q[2],
                    ]
                } else {
                    [2.0 * obj.p[0], 2.0 * obj.p[1], 2.0 * obj.p[2]]
                };
                let wm = DMatrix::from_diagonal(&DVector::from_row_slice(&w));
                hess += jk.transpose() * wm * jk;
            }
            for k in 0..n {
                hess[(2 * k, 2 * k)] += 2.0 * obj.dt * obj.r[0];
                hess[(2 * k + 1, 2 * k + 1)] += 2.0 * obj.dt * obj.r[1];
            }
            // Input rates: row k of the difference operator D is e_k − e_{k−1} per input component
            // (only e_0 at k = 0, whose v_{−1} is data; no row at k = 0 without an applied input).
            if settings.formulation == crate::solver::Formulation::Smooth {
                let w = settings.increment_weight;
                for k in 0..n {
                    if k == 0 && prev.is_empty() {
                        continue;
                    }
                    for c in 0..2 {
                        let mut row = DVector::<f64>::zeros(m);
                        row[2 * k + c] = 1.0;
                        if k >= 1 {
                            row[2 * k - 2 + c] = -1.0;
                        }
                        hess += (2.0 * w[c] / obj.dt) * &row * row.transpose();
                    }
                }
            }
            let g = DVector::from_row_slice(&solver.grad);
            let dense = -hess.cholesky().unwrap().solve(&g);
            for i in 0..m {
                assert!(
                    (d[i] - dense[i]).abs() < 1e-6 * (1.0 + dense[i].abs()),
                    "{:?} i={i}: Riccati {} vs dense {}",
                    settings.formulation,
                    d[i],
                    dense[i]
                );
            }
        }
    }

    /// `Σ_i λ_i ∇²F_i` of the RK4 map by central differences of the exact RK4 sensitivities
    /// (`∇(λᵀF) = [A | B]ᵀλ` from `stage_map_sens`): independent of the Taylor formulas.
    fn lagrangian_hessian_by_differences(
        z: [f64; 5],
        w: f64,
        h: f64,
        p: &OcpParams,
        lam: &[f64; 3],
    ) -> [[f64; 5]; 5] {
        let grad = |z: [f64; 5]| {
            let (_, s) =
                super::super::ocp::stage_map_sens(&[z[0], z[1], z[2]], [z[3], z[4]], w, h, p);
            let mut g = [0.0; 5];
            for (j, gj) in g.iter_mut().enumerate() {
                *gj = (0..3).map(|i| lam[i] * s[5 * i + j]).sum();
            }
            g
        };
        let mut t = [[0.0; 5]; 5];
        let e = 1e-5;
        for j in 0..5 {
            let (mut zp, mut zm) = (z, z);
            zp[j] += e;
            zm[j] -= e;
            let (gp, gm) = (grad(zp), grad(zm));
            for i in 0..5 {
                t[i][j] = (gp[i] - gm[i]) / (2.0 * e);
            }
        }
        t
    }

    #[test]
    fn second_order_dynamics_term_matches_the_rk4_map_to_third_order() {
        // The Newton variant's stage term T = Σ λ_i ∇²F_i from the Taylor expansion to O(h²) must
        // match the exact RK4 map's (central differences of its sensitivities) up to O(h³): the error
        // shrinks ≈ 8× when h halves, and it is small against T itself (far from the path, where the
        // Gauss–Newton model misses T, and near it).
        let p = OcpParams::default();
        let cases = [
            ([8.0, -3.0, 1.2, 0.7, 0.15], 0.0167, [30.0, -20.0, 5.0]),
            ([0.3, -0.2, 0.6, 0.45, -0.05], 0.0167, [2.0, -3.0, 1.0]),
            ([-5.0, 6.0, -1.4, 0.0, -0.2], 0.0, [-12.0, 40.0, -7.0]),
        ];
        for (z, w, lam) in cases {
            let mut errs = [0.0; 2];
            for (e, h) in errs.iter_mut().zip([0.1, 0.05]) {
                let approx = stage_lagrangian_hessian(
                    &[z[0], z[1], z[2]],
                    z[2].sin_cos(),
                    [z[3], z[4]],
                    w,
                    h,
                    &p,
                    &lam,
                );
                let exact = lagrangian_hessian_by_differences(z, w, h, &p, &lam);
                let scale = exact.iter().flatten().fold(0.0f64, |m, v| m.max(v.abs()));
                let err = (0..5)
                    .flat_map(|i| (0..5).map(move |j| (i, j)))
                    .map(|(i, j)| (approx[i][j] - exact[i][j]).abs())
                    .fold(0.0f64, f64::max);
                assert!(
                    err < 0.02 * scale,
                    "{z:?} h={h}: error {err:e} vs |T| {scale:e}"
                );
                *e = err;
            }
            let order = (errs[0] / errs[1]).log2();
            assert!(
                order > 2.5,
                "{z:?}: error {errs:?}, observed order {order:.2}"
            );
        }
    }

    #[test]
    fn newton_direction_is_closer_to_the_exact_newton_step_than_gauss_newton() {
        // Unconstrained (tiny γ, clf off) at states away from the path: the exact Newton step
        // −H⁻¹∇J with H the Hessian of J by central differences of the exact gradient; the
        // structured Newton direction must be much closer to it than the Gauss–Newton one (which
        // misses the adjoint-weighted curvature of the dynamics altogether).
        let n = 20;
        for (chi0, form) in [
            ([2.0, -1.5, 0.4], crate::solver::Formulation::Paper),
            ([4.0, 3.0, -0.8], crate::solver::Formulation::Smooth),
        ] {
            let settings = LnmpcSettings {
                horizon_steps: n,
                clf: ClfMode::Off,
                formulation: form,
                ..LnmpcSettings::default()
            };
            let psid: Vec<f64> = (0..n).map(|k| 0.0167 + 0.001 * k as f64).collect();
            let prev = [[0.45, 0.03]];
            let prob = OcpProblem {
                chi0,
                psid_dot: &psid,
                params: OcpParams::default(),
                prev_inputs: &prev,
            };
            let mut solver = LnmpcSolver::new(settings).unwrap();
            let mut rng = Rng::new(5);
            for k in 0..n {
                solver.u[2 * k] = rng.uniform_in(0.3, 0.7);
                solver.u[2 * k + 1] = rng.uniform_in(-0.1, 0.1);
            }
            let obj = solver.obj;
            let g0 = {
                let mut g = vec![0.0; 2 * n];
                obj.cost_grad(
                    &solver.u,
                    &prob,
                    &mut solver.states,
                    &mut solver.sens,
                    &mut g,
                );
                g
            };
            let m = 2 * n;
            let mut hess = DMatrix::<f64>::zeros(m, m);
            let (mut st, mut se) = (vec![[0.0; 3]; n + 1], vec![[0.0; 15]; n]);
            let e = 1e-6;
            for j in 0..m {
                let (mut up, mut um) = (solver.u.clone(), solver.u.clone());
                up[j] += e;
                um[j] -= e;
                let (mut gp, mut gm) = (vec![0.0; m], vec![0.0; m]);
                obj.cost_grad(&up, &prob, &mut st, &mut se, &mut gp);
                obj.cost_grad(&um, &prob, &mut st, &mut se, &mut gm);
                for i in 0..m {
                    hess[(i, j)] = (gp[i] - gm[i]) / (2.0 * e);
                }
            }
            let hess = 0.5 * (&hess + hess.transpose());
            let exact = -hess
                .cholesky()
                .expect("positive definite here")
                .solve(&DVector::from_row_slice(&g0));
            let mut dir = |newton: bool| {
                obj.cost_grad(
                    &solver.u,
                    &prob,
                    &mut solver.states,
                    &mut solver.sens,
                    &mut solver.grad,
                );
                let half = obj.clf_halfplane(&prob);
                let (mut ubar, mut r) = (solver.ubar.clone(), solver.r.clone());
                solver.forward_backward(
                    &solver.u,
                    &solver.grad,
                    1e-8,
                    &mut ubar,
                    &mut r,
                    &prob,
                    half,
                );
                solver.ubar = ubar;
                solver.r = r;
                assert!(solver
                    .gn_direction_with(&prob, half, 1e-8, newton)
                    .is_some());
                DVector::from_row_slice(&solver.d)
            };
            let (dn, dg) = (dir(true), dir(false));
            let (en, eg) = ((&dn - &exact).norm(), (&dg - &exact).norm());
            // Measured: [2, −1.5, 0.4] Newton 5.7, Gauss–Newton 55 against |exact| 58 (the rest is the
            // O(δ³) term of the stage Hessians, amplified by the conditioning of H).
            assert!(
                en < 0.25 * eg && en < 0.15 * exact.norm(),
                "{chi0:?}: |newton − exact| {en:e}, |gauss-newton − exact| {eg:e}, |exact| {:e}",
                exact.norm()
            );
        }
    }

    /// The Riccati recursion as it was before the structure of the sensitivities and of the free
    /// basis was used (every product of the dense 3×5 `[A | B]` and of `Z` formed, the fixed part
    /// substituted at every stage, full blocks symmetrised): the reference of
    /// `structured_recursion_is_the_dense_one` (same Newton term, `stage_lagrangian_hessian`, whose
    /// own check is `second_order_dynamics_term_matches_the_rk4_map_to_third_order`).
    #[allow(clippy::needless_range_loop)] // indexed loops read like the matrix algebra
    fn riccati_backward_dense(this: &mut LnmpcSolver, prob: &OcpProblem<'_>, newton: bool) -> bool {
        let n = this.obj.n;
        let o = this.obj;
        let p = &prob.params;
        let h = o.dt;
        let inc_on = o.inc != [0.0; 2];
        let xn = this.states[n];
        let mut pxx = [[0.0; 3]; 3];
        let mut pxp = [[0.0; 2]; 3];
        let mut ppp = [[0.0; 2]; 2];
        let mut px = [0.0; 3];
        let mut pp = [0.0; 2];
        for i in 0..3 {
            pxx[i][i] = 2.0 * o.p[i];
            px[i] = 2.0 * o.p[i] * xn[i];
        }
        // Adjoint λ_{k+1} of the rollout at u (as in `Objective::cost_grad`).
        let mut lam = px;
        // (ψ_{k+1}, sin ψ_{k+1}, cos ψ_{k+1}) for the Newton term.
        let mut heading: Option<(f64, f64, f64)> = None;
        for k in (0..n).rev() {
            let s = &this.sens[k];
            let a = [
                [s[0], s[1], s[2]],
                [s[5], s[6], s[7]],
                [s[10], s[11], s[12]],
            ];
            let b = [[s[3], s[4]], [s[8], s[9]], [s[13], s[14]]];
            let x = this.states[k];
            let v = [this.u[2 * k], this.u[2 * k + 1]];
            let vr = o.vref(prob.psid_dot[k], p);
            // Stage model: ½[δχ; δp; δv]ᵀ H [·] + [qχ; qp; r]ᵀ[·] with Hpp = diag(c), Hvp = −diag(c).
            let mut hxx = [[0.0; 3]; 3];
            let mut hvx = [[0.0; 3]; 2];
            let mut hvv = [[0.0; 2]; 2];
            let mut qx = [0.0; 3];
            let mut rv = [0.0; 2];
            let mut c = [0.0; 2];
            let mut qp = [0.0; 2];
            for i in 0..3 {
                hxx[i][i] = 2.0 * h * o.q[i];
                qx[i] = 2.0 * h * o.q[i] * x[i];
            }
            for i in 0..2 {
                hvv[i][i] = 2.0 * h * o.r[i];
                rv[i] = 2.0 * h * o.r[i] * (v[i] - vr[i]);
            }
            if inc_on {
                // Input rate v − p with p = v_{k−1}, where that input exists.
                let before = if k >= 1 {
                    Some([this.u[2 * k - 2], this.u[2 * k - 1]])
                } else {
                    prob.prev_inputs.first().copied()
                };
                if let Some(pr) = before {
                    for i in 0..2 {
                        c[i] = 2.0 * o.inc[i] / h;
                        let d = c[i] * (v[i] - pr[i]);
                        hvv[i][i] += c[i];
                        rv[i] += d;
                        qp[i] = -d;
                    }
                }
            }
            if k >= 1 && o.clf == ClfMode::All {
                let (g, dg) = o.clf_g(&x, v, p);
                if g > 0.0 {
                    let cc = 2.0 * h * o.rho;
                    for i in 0..3 {
                        qx[i] += cc * g * dg[i];
                        for j in 0..3 {
                            hxx[i][j] += cc * dg[i] * dg[j];
                        }
                    }
                    for i in 0..2 {
                        rv[i] += cc * g * dg[3 + i];
                        for j in 0..2 {
                            hvv[i][j] += cc * dg[3 + i] * dg[3 + j];
                        }
                        for j in 0..3 {
                            hvx[i][j] += cc * dg[3 + i] * dg[j];
                        }
                    }
                }
            }
            // λ_k = ∇_χ ℓ_k + A_kᵀ λ_{k+1} (before λ is replaced below).
            let mut lam_k = qx;
            for i in 0..3 {
                for j in 0..3 {
                    lam_k[i] += a[j][i] * lam[j];
                }
            }
            if newton {
                // sin, cos of ψ_k by rotation from ψ_{k+1}'s (a small angle; libm otherwise).
                let psi = x[2];
                let sc = match heading {
                    Some((pn, sn, cn)) if (psi - pn).abs() <= 0.125 => {
                        let (sd, cd) = small_angle_sin_cos(psi - pn);
                        (sn * cd + cn * sd, cn * cd - sn * sd)
                    }
                    _ => psi.sin_cos(),
                };
                heading = Some((psi, sc.0, sc.1));
                let t = stage_lagrangian_hessian(&x, sc, v, prob.psid_dot[k], h, p, &lam);
                // Its non-zero entries (`stage_lagrangian_hessian`): ψψ, and r with x, y, ψ, u, r.
                hxx[2][2] += t[2][2];
                hvx[1][0] += t[4][0];
                hvx[1][1] += t[4][1];
                hvx[1][2] += t[4][2];
                hvv[0][1] += t[3][4];
                hvv[1][0] += t[4][3];
                hvv[1][1] += t[4][4];
            }
            lam = lam_k;
            // Q-function blocks: PA = Pχχ A, M = Pχχ B + Pχp.
            let mut pa = [[0.0; 3]; 3];
            let mut m = [[0.0; 2]; 3];
            for i in 0..3 {
                for j in 0..3 {
                    pa[i][j] = pxx[i][0] * a[0][j] + pxx[i][1] * a[1][j] + pxx[i][2] * a[2][j];
                }
                for j in 0..2 {
                    m[i][j] =
                        pxx[i][0] * b[0][j] + pxx[i][1] * b[1][j] + pxx[i][2] * b[2][j] + pxp[i][j];
                }
            }
            let mut qxx = hxx;
            let mut gx = qx;
            for i in 0..3 {
                for j in 0..3 {
                    qxx[i][j] += a[0][i] * pa[0][j] + a[1][i] * pa[1][j] + a[2][i] * pa[2][j];
                }
                gx[i] += a[0][i] * px[0] + a[1][i] * px[1] + a[2][i] * px[2];
            }
            let mut qvx = hvx;
            let mut qvv = hvv;
            let mut gv = rv;
            for i in 0..2 {
                for j in 0..3 {
                    qvx[i][j] += m[0][i] * a[0][j] + m[1][i] * a[1][j] + m[2][i] * a[2][j];
                }
                for j in 0..2 {
                    qvv[i][j] += b[0][i] * m[0][j]
                        + b[1][i] * m[1][j]
                        + b[2][i] * m[2][j]
                        + pxp[0][i] * b[0][j]
                        + pxp[1][i] * b[1][j]
                        + pxp[2][i] * b[2][j]
                        + ppp[i][j];
                }
                gv[i] += b[0][i] * px[0] + b[1][i] * px[1] + b[2][i] * px[2] + pp[i];
            }
            // The fixed part δv = cst + Z w: its effect on the z-linear and v-linear terms.
            let cst = [this.ubar[2 * k] - v[0], this.ubar[2 * k + 1] - v[1]];
            let mut gp = qp;
            for i in 0..2 {
                gp[i] -= c[i] * cst[i];
                gv[i] += qvv[i][0] * cst[0] + qvv[i][1] * cst[1];
            }
            for j in 0..3 {
                gx[j] += qvx[0][j] * cst[0] + qvx[1][j] * cst[1];
            }
            // Reduce onto the free basis: Qwz = Zᵀ[Qvχ, Qvp], Qww = Zᵀ Qvv Z, qw = Zᵀ gv (the
            // unused columns of Z are zero, so fixed-length loops give zero rows there).
            let fb = this.gn_basis[k];
            let mut qwz = [[0.0; 5]; 2];
            let mut qww = [[0.0; 2]; 2];
            let mut qw = [0.0; 2];
            for cc in 0..2 {
                let z = fb.z[cc];
                for j in 0..3 {
                    qwz[cc][j] = z[0] * qvx[0][j] + z[1] * qvx[1][j];
                }
                qwz[cc][3] = -z[0] * c[0];
                qwz[cc][4] = -z[1] * c[1];
                qw[cc] = z[0] * gv[0] + z[1] * gv[1];
                for c2 in 0..2 {
                    let z2 = fb.z[c2];
                    qww[cc][c2] = z[0] * (qvv[0][0] * z2[0] + qvv[0][1] * z2[1])
                        + z[1] * (qvv[1][0] * z2[0] + qvv[1][1] * z2[1]);
                }
            }
            // K = −Qww⁻¹ Qwz, k = −Qww⁻¹ qw (m ≤ 2: explicit inverse).
            let mut inv = [[0.0; 2]; 2];
            match fb.m {
                1 => {
                    if !(qww[0][0] > 0.0 && qww[0][0].is_finite()) {
                        return false;
                    }
                    inv[0][0] = 1.0 / qww[0][0];
                }
                2 => {
                    let det = qww[0][0] * qww[1][1] - qww[0][1] * qww[1][0];
                    if !(det > 0.0 && qww[0][0] > 0.0 && det.is_finite()) {
                        return false;
                    }
                    let id = 1.0 / det;
                    inv = [
                        [qww[1][1] * id, -qww[0][1] * id],
                        [-qww[1][0] * id, qww[0][0] * id],
                    ];
                }
                _ => {}
            }
            let mut kg = [[0.0; 5]; 2];
            let mut kf = [0.0; 2];
            for cc in 0..2 {
                for j in 0..5 {
                    kg[cc][j] = -(inv[cc][0] * qwz[0][j] + inv[cc][1] * qwz[1][j]);
                }
                kf[cc] = -(inv[cc][0] * qw[0] + inv[cc][1] * qw[1]);
            }
            this.gn_gain[k] = kg;
            this.gn_ff[k] = kf;
            // P_k = Qzz + Qwzᵀ K (Qχp = 0, Qpp = diag(c)), p_k = g_z + Qwzᵀ k (symmetrised).
            for i in 0..3 {
                for j in 0..3 {
                    pxx[i][j] = qxx[i][j] + qwz[0][i] * kg[0][j] + qwz[1][i] * kg[1][j];
                }
                for j in 0..2 {
                    pxp[i][j] = qwz[0][i] * kg[0][3 + j] + qwz[1][i] * kg[1][3 + j];
                }
                px[i] = gx[i] + qwz[0][i] * kf[0] + qwz[1][i] * kf[1];
            }
            for i in 0..2 {
                for j in 0..2 {
                    ppp[i][j] = qwz[0][3 + i] * kg[0][3 + j] + qwz[1][3 + i] * kg[1][3 + j];
                }
                ppp[i][i] += c[i];
                pp[i] = gp[i] + qwz[0][3 + i] * kf[0] + qwz[1][3 + i] * kf[1];
            }
            for i in 0..3 {
                for j in 0..i {
                    let s = 0.5 * (pxx[i][j] + pxx[j][i]);
                    pxx[i][j] = s;
                    pxx[j][i] = s;
                }
            }
            let s = 0.5 * (ppp[0][1] + ppp[1][0]);
            ppp[0][1] = s;
            ppp[1][0] = s;
        }
        px.iter().all(|v| v.is_finite())
    }

    #[test]
    fn structured_recursion_is_the_dense_one() {
        // Random linearisation points (inputs in and on the box, so the sensitivities are the RK4
        // map's own), random free bases of every kind (none, one unit vector, a unit line direction
        // at stage 0, both inputs), with and without the Newton term, the input-rate term (with and
        // without an applied input) and the softened CLF: gains, feed-forwards and the value
        // function's finiteness must be those of the dense recursion to rounding (the structured one
        // leaves out the products with the known zeros and ones, forms the symmetric blocks once and
        // the p-blocks from the gains: observed ≤ 4e-15 relative).
        let n = 12;
        let settings = [
            LnmpcSettings {
                horizon_steps: n,
                ..LnmpcSettings::default()
            },
            LnmpcSettings {
                horizon_steps: n,
                clf: ClfMode::All,
                terminal_diag: Some([1.0, 2.0, 3.0]),
                ..LnmpcSettings::default()
            },
            LnmpcSettings {
                horizon_steps: n,
                ..LnmpcSettings::paper()
            },
        ];
        let mut rng = Rng::new(17);
        let mut worst = 0.0f64;
        for (case, s) in settings.iter().enumerate() {
            for trial in 0..40 {
                let prev = [[rng.uniform_in(0.0, 1.0), rng.uniform_in(-0.2, 0.2)]];
                let prev: &[[f64; 2]] = if trial % 3 == 0 { &[] } else { &prev };
                let psid: Vec<f64> = (0..n).map(|_| rng.uniform_in(-0.05, 0.05)).collect();
                let prob = OcpProblem {
                    chi0: [
                        rng.uniform_in(-8.0, 8.0),
                        rng.uniform_in(-8.0, 8.0),
                        rng.uniform_in(-1.5, 1.5),
                    ],
                    psid_dot: &psid,
                    params: OcpParams::default(),
                    prev_inputs: prev,
                };
                let mut solver = LnmpcSolver::new(s.clone()).unwrap();
                let bx = prob.params.input_box;
                for k in 0..n {
                    solver.u[2 * k] = rng.uniform_in(bx.u_min, bx.u_max);
                    solver.u[2 * k + 1] = rng.uniform_in(bx.r_min, bx.r_max);
                    solver.ubar[2 * k] = rng.uniform_in(bx.u_min, bx.u_max);
                    solver.ubar[2 * k + 1] = rng.uniform_in(bx.r_min, bx.r_max);
                    let kind = (rng.uniform_in(0.0, 5.0) as usize).min(4);
                    let mut fb = FreeBasis::default();
                    match kind {
                        0 => {}
                        1 => {
                            fb.m = 1;
                            fb.z[0] = [1.0, 0.0];
                        }
                        2 => {
                            fb.m = 1;
                            fb.z[0] = [0.0, 1.0];
                        }
                        3 if k == 0 => {
                            let t: f64 = rng.uniform_in(-3.0, 3.0);
                            fb.m = 1;
                            fb.z[0] = [t.cos(), t.sin()];
                        }
                        _ => {
                            fb.m = 2;
                            fb.z = [[1.0, 0.0], [0.0, 1.0]];
                        }
                    }
                    solver.gn_basis[k] = fb;
                }
                let obj = solver.obj;
                obj.cost_grad(
                    &solver.u,
                    &prob,
                    &mut solver.states,
                    &mut solver.sens,
                    &mut solver.grad,
                );
                for newton in [false, true] {
                    let ok_dense = riccati_backward_dense(&mut solver, &prob, newton);
                    let (kd, fd) = (solver.gn_gain.clone(), solver.gn_ff.clone());
                    let ok = if newton {
                        solver.riccati_backward::<true>(&prob)
                    } else {
                        solver.riccati_backward::<false>(&prob)
                    };
                    assert_eq!(ok, ok_dense, "case {case} trial {trial} newton {newton}");
                    if !ok {
                        continue;
                    }
                    for k in 0..n {
                        let m = solver.gn_basis[k].m;
                        for c in 0..m {
                            let pairs = (0..5)
                                .map(|j| (solver.gn_gain[k][c][j], kd[k][c][j]))
                                .chain([(solver.gn_ff[k][c], fd[k][c])]);
                            for (a, b) in pairs {
                                let e = (a - b).abs() / (1.0 + b.abs());
                                worst = worst.max(e);
                                assert!(
                                    e <= 1e-10,
                                    "case {case} trial {trial} newton {newton} stage {k}: {a} vs {b}"
                                );
                            }
                        }
                    }
                }
            }
        }
        eprintln!("structured vs dense recursion: worst relative difference {worst:e}");
    }

    #[test]
    fn work_stays_within_the_documented_bound() {
        // docs/solver.md, "Worst case per step": converged ≤ 2 + 5I gradient passes, ≤ I + 62 cost
        // passes, ≤ I recursions; rti ≤ I + 1, ≤ 4I, = I. Warm sequences along a random walk of the
        // state from far from the path to near it, small and default iteration limits, both
        // formulations.
        for (mode, limit) in [
            (SolverMode::Converged, 2u32),
            (SolverMode::Converged, 500),
            (SolverMode::Rti, 1),
            (SolverMode::Rti, 3),
        ] {
            for formulation in [
                crate::solver::Formulation::Paper,
                crate::solver::Formulation::Smooth,
            ] {
                let settings = LnmpcSettings {
                    mode,
                    max_iterations: limit,
                    rti_iterations: limit,
                    formulation,
                    ..LnmpcSettings::default()
                };
                let n = settings.horizon_steps;
                let mut solver = LnmpcSolver::new(settings).unwrap();
                let psid = vec![0.5 / 30.0; n];
                let mut rng = Rng::new(3);
                let mut chi = [8.0, -6.0, 1.2];
                let mut prev = [0.5, 0.0];
                for step in 0..60 {
                    let p = [prev];
                    let prob = OcpProblem {
                        chi0: chi,
                        psid_dot: &psid,
                        params: OcpParams::default(),
                        prev_inputs: &p,
                    };
                    let out = solver.solve(&prob, InitialGuess::Shifted).unwrap();
                    let w = out.work;
                    let (g, c, r) = match mode {
                        SolverMode::Converged => (2 + 5 * limit, limit + 62, limit),
                        SolverMode::Rti => (limit + 1, 4 * limit, limit),
                    };
                    assert!(
                        w.gradient_passes <= g && w.cost_passes <= c && w.gn_directions <= r,
                        "{mode:?} limit {limit} step {step}: {w:?}"
                    );
                    prev = out.first_input;
                    for (i, x) in chi.iter_mut().enumerate() {
                        *x = 0.9 * *x + rng.uniform_in(-0.2, 0.2) * if i == 2 { 0.3 } else { 1.0 };
                    }
                }
            }
        }
    }

    #[test]
    fn kkt_residual_is_zero_at_a_solution_and_not_fooled_by_a_corner() {
        // (a) A solve to a tight tolerance ends at a KKT point: residual ≈ 0.
        let settings = LnmpcSettings {
            tolerance: 1e-10,
            max_iterations: 20_000,
            ..LnmpcSettings::paper()
        };
        let n = settings.horizon_steps;
        let mut solver = LnmpcSolver::new(settings).unwrap();
        let psid = vec![0.5 / 30.0; n];
        let prob = OcpProblem {
            chi0: [0.3, -0.2, 0.1],
            psid_dot: &psid,
            params: OcpParams::default(),
            prev_inputs: &[],
        };
        let out = solver.solve(&prob, InitialGuess::Auxiliary).unwrap();
        assert_eq!(out.status, SolverStatus::Converged);
        let at_solution = solver.kkt_residual(&prob);
        assert!(at_solution < 1e-8, "{at_solution}");
        // (b) Every input at the box's upper corner (u = 1 m/s, r = 0.2 rad/s) near the path is not a
        // solution: the paper's cost pulls u down, so −∇J points into the box at every stage. The
        // fixed-point residual with a large step γ is tiny there (the step just jumps to the other
        // corner: ‖R‖/γ ≤ 1/γ), the KKT residual is not.
        let corner = vec![[1.0, 0.2]; n];
        solver.sol.copy_from_slice(&corner);
        let kkt = solver.kkt_residual(&prob);
        assert!(kkt > 1e-2, "{kkt}");
        let gamma = 1e6;
        let mut u = vec![0.0; 2 * n];
        for k in 0..n {
            u[2 * k] = corner[k][0];
            u[2 * k + 1] = corner[k][1];
        }
        let mut g = vec![0.0; 2 * n];
        let obj = solver.obj;
        obj.cost_grad(&u, &prob, &mut solver.states, &mut solver.sens, &mut g);
        let half = obj.clf_halfplane(&prob);
        let (mut ubar, mut r) = (vec![0.0; 2 * n], vec![0.0; 2 * n]);
        solver.forward_backward(&u, &g, gamma, &mut ubar, &mut r, &prob, half);
        let fixed_point = inf_norm(&r) / gamma;
        assert!(fixed_point < 1e-5, "{fixed_point}");
    }
}
