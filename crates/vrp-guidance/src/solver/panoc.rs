//! PANOC (Stella, Themelis, Sopasakis & Patrinos 2017) specialised to the LNMPC OCP.
//!
//! With `T(U) = Π(U − γ∇J(U))` the projected-gradient map and `R(U) = U − T(U)` its fixed-point
//! residual, each iteration
//! 1. checks the Lipschitz estimate `L` on the descent lemma at `T(U)` (halving `γ = 0.95/L` if needed);
//! 2. stops when `‖R(U)‖∞/γ ≤ tol` (the returned sequence is `T(U)`, always feasible);
//! 3. takes `U⁺ = U − (1 − τ)R(U) + τ d` with the L-BFGS direction `d = −H R(U)` (pairs
//!    `s = U⁺ − U`, `y = R(U⁺) − R(U)`) — in `converged` mode the Gauss–Newton direction of
//!    `LnmpcSolver::gn_direction` instead, until it has been cut back `GN_REJECTS` times —,
//!    halving τ until the forward–backward envelope
//!    `φ_γ(U) = J(U) − ∇J(U)ᵀR(U) + ‖R(U)‖²/(2γ)` decreases by `σ‖R(U)‖²`; `τ = 0` is the plain
//!    projected-gradient step, which always passes, so the method is globally convergent to a
//!    stationary point.
//!
//! All buffers are allocated in [`LnmpcSolver::new`]; [`LnmpcSolver::solve`] does not allocate.

use super::ocp::{clf_g, clf_halfplane, project_stage0, stage_map, Objective, OcpProblem};
use super::{ClfMode, FaultInjection, LnmpcSettings, OcpError, SolverMode, SolverStatus};
use crate::ConfigError;
use std::time::Instant;

/// Gauss–Newton directions cut back by the line search this many times in one solve switch the
/// solve over to L-BFGS (measured best of 1, 2, 5, 15, 40 and never; docs/solver.md).
const GN_REJECTS: u32 = 15;

/// Where a solve starts.
#[derive(Debug, Clone, Copy)]
pub enum InitialGuess<'a> {
    /// Cold start: the auxiliary law (43), clipped, applied in closed loop along the horizon.
    Auxiliary,
    /// Warm start: the previous solution shifted by one stage (last input repeated); the auxiliary-law
    /// rollout if there is no previous solution.
    Shifted,
    /// Cold start from several guesses, solved in turn, the lowest-cost solution kept: the auxiliary
    /// law (43) rolled out over the horizon ([`Self::Auxiliary`]), the steady input `[U_d, ψ̇_d,k]`, and
    /// zero input (each clipped into the box). Far from the path the problem has several local minima
    /// and the auxiliary-law start alone ends in a worse one on a few percent of the states
    /// (`docs/solver.md`, "Far from the path"); the kept solution is never worse than that start's.
    /// Up to three solves' work: for tools (`vrpg ocp`) and a law's own first step if it wants it.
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
        let bx = &prob.params.input_box;
        let half = clf_halfplane(&prob.chi0, &prob.params);
        let mut worst = 0.0f64;
        for k in 0..n {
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

    fn project(&self, v: &mut [f64], prob: &OcpProblem<'_>, half: ([f64; 2], f64)) {
        let bx = &prob.params.input_box;
        let w0 = if self.obj.clf == ClfMode::Off {
            let (a, b) = bx.clip(v[0], v[1]);
            [a, b]
        } else {
            project_stage0([v[0], v[1]], half.0, half.1, bx)
        };
        v[0] = w0[0];
        v[1] = w0[1];
        for k in 1..self.obj.n {
            let (a, b) = bx.clip(v[2 * k], v[2 * k + 1]);
            v[2 * k] = a;
            v[2 * k + 1] = b;
        }
    }

    /// `ubar = Π(u − γ g)`, `r = u − ubar`.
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
    ) {
        for i in 0..u.len() {
            ubar[i] = u[i] - gamma * g[i];
        }
        self.project(ubar, prob, half);
        for i in 0..u.len() {
            r[i] = u[i] - ubar[i];
        }
    }

    fn lbfgs_direction(&mut self) {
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
        let half = clf_halfplane(&prob.chi0, &prob.params);
        self.work = SolveWork::default();
        let (status, iterations, residual) = if cold {
            // Multi-start: keep the lowest-cost solution (in `best_u`), sum the work.
            let mut best: Option<(f64, SolverStatus, f64)> = None;
            let mut its = 0u32;
            for start in [
                InitialGuess::Auxiliary,
                InitialGuess::Steady,
                InitialGuess::Zero,
            ] {
                self.initial_guess(prob, start)?;
                let (st, it, res) = self.panoc(prob, half, t0, false);
                its += it;
                let c = self.obj.cost(&self.ubar, prob, &mut self.states);
                self.work.cost_passes += 1;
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
            (st, its, res)
        } else {
            self.initial_guess(prob, guess)?;
            self.panoc(prob, half, t0, warm)
        };
        // Publish the solution ubar (feasible by construction) and its predicted states.
        let cost = self.obj.cost(&self.ubar, prob, &mut self.states);
        self.work.cost_passes += 1;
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

    /// The PANOC loop; leaves the answer in `self.ubar`, counts its work in `self.work`. Returns
    /// (status, iterations, residual).
    fn panoc(
        &mut self,
        prob: &OcpProblem<'_>,
        half: ([f64; 2], f64),
        t0: Instant,
        warm: bool,
    ) -> (SolverStatus, u32, f64) {
        let s = &self.settings;
        let (limit, check_conv) = match s.mode {
            SolverMode::Converged => (s.max_iterations, true),
            SolverMode::Rti => (s.rti_iterations, false),
        };
        let (tol, budget) = (s.tolerance, s.time_budget_us.unwrap_or(f64::INFINITY));
        // Gauss–Newton directions in `converged` mode until they have been cut back by the line
        // search `GN_REJECTS` times in this solve (far from the path, or a chattering active set),
        // then L-BFGS, which carries its pairs from the Gauss–Newton steps. `rti` keeps L-BFGS: its
        // per-iteration cost is what the 50 µs target is about.
        let mut use_gn = s.mode == SolverMode::Converged;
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
        let mut f_u = self.obj.cost_grad(
            &self.u,
            prob,
            &mut self.states,
            &mut self.sens,
            &mut self.grad,
        );
        self.work.gradient_passes += 1;
        if !f_u.is_finite() || !self.grad.iter().all(|g| g.is_finite()) {
            self.ubar.copy_from_slice(&self.u);
            return (SolverStatus::NumericalFailure, 0, f64::NAN);
        }
        let n2 = self.u.len();
        let mut lip = if carry {
            self.lip
        } else {
            self.estimate_lipschitz(prob)
        };
        let mut gamma = 0.95 / lip;

        let mut ubar = std::mem::take(&mut self.ubar);
        let mut r = std::mem::take(&mut self.r);
        self.forward_backward(&self.u, &self.grad, gamma, &mut ubar, &mut r, prob, half);
        self.ubar = ubar;
        self.r = r;

        let mut it = 0u32;
        loop {
            // 1. Lipschitz check at ubar: J(ū) ≤ J(u) − ∇Jᵀr + L/2‖r‖².
            let mut tries = 0;
            loop {
                let f_bar = self.obj.cost(&self.ubar, prob, &mut self.states_bar);
                self.work.cost_passes += 1;
                let rr = dot(&self.r, &self.r);
                let gr = dot(&self.grad, &self.r);
                if !f_bar.is_finite() {
                    return (SolverStatus::NumericalFailure, it, f64::NAN);
                }
                if f_bar <= f_u - gr + 0.5 * lip * rr + 1e-12 * f_u.abs() || tries >= 60 {
                    self.lip = lip;
                    break;
                }
                lip *= 2.0;
                gamma *= 0.5;
                self.work.step_halvings += 1;
                self.mem_len = 0;
                self.mem_head = 0;
                tries += 1;
                let mut ubar = std::mem::take(&mut self.ubar);
                let mut r = std::mem::take(&mut self.r);
                self.forward_backward(&self.u, &self.grad, gamma, &mut ubar, &mut r, prob, half);
                self.ubar = ubar;
                self.r = r;
            }
            // 2. Termination.
            let res = inf_norm(&self.r) / gamma;
            if !res.is_finite() {
                return (SolverStatus::NumericalFailure, it, res);
            }
            if check_conv && res <= tol {
                return (SolverStatus::Converged, it, res);
            }
            if it >= limit {
                return (SolverStatus::MaxIterations, it, res);
            }
            if t0.elapsed().as_secs_f64() * 1e6 > budget {
                return (SolverStatus::TimeOut, it, res);
            }
            // 3. Direction (Gauss–Newton on the free inputs in `converged` mode, else L-BFGS) and
            //    FBE line search.
            let gn_step = use_gn && self.gn_direction(prob, half, gamma);
            if use_gn {
                self.work.gn_directions += 1;
            }
            if !gn_step {
                self.lbfgs_direction();
                self.work.lbfgs_directions += 1;
            }
            let rr = dot(&self.r, &self.r);
            let phi = f_u - dot(&self.grad, &self.r) + rr / (2.0 * gamma);
            let sigma = 0.5 * (1.0 - gamma * lip) / (2.0 * gamma);
            let mut tau = 1.0;
            let f_new = loop {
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
                self.forward_backward(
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
                let phi_new = f_new - dot(&self.grad_new, &self.r_new)
                    + dot(&self.r_new, &self.r_new) / (2.0 * gamma);
                if tau == 0.0 || (phi_new.is_finite() && phi_new <= phi - sigma * rr) {
                    break f_new;
                }
                tau *= 0.5;
                if tau < 1.0 / 1024.0 {
                    tau = 0.0;
                }
            };
            if !f_new.is_finite() {
                return (SolverStatus::NumericalFailure, it, f64::NAN);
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
            it += 1;
        }
    }
}

/// The free directions of one stage's input step in the Gauss–Newton subproblem: `m` columns of `z`
/// (unit vectors in `(u, r)`), `m ∈ {0, 1, 2}`.
#[derive(Debug, Clone, Copy, Default)]
struct FreeBasis {
    m: usize,
    z: [[f64; 2]; 2],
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
    /// the projected-gradient step, so global convergence is that of PANOC. Returns false (and the
    /// caller uses L-BFGS) on a non-finite or singular subproblem.
    // Indexed loops over 3×3 / 2×3 arrays read like the matrix algebra they implement.
    #[allow(clippy::needless_range_loop)]
    fn gn_direction(&mut self, prob: &OcpProblem<'_>, half: ([f64; 2], f64), gamma: f64) -> bool {
        let n = self.obj.n;
        let o = self.obj;
        let p = &prob.params;
        let bx = &p.input_box;
        // 1. Free subspace of each stage, as the projection in `forward_backward` decided it.
        for k in 0..n {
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
                let (cu, cr) = bx.clip(
                    self.u[0] - gamma * self.grad[0],
                    self.u[1] - gamma * self.grad[1],
                );
                if aa > 0.0 && a[0] * cu + a[1] * cr > b {
                    fb = FreeBasis::default();
                    if fu && fr {
                        let na = aa.sqrt();
                        fb.z[0] = [-a[1] / na, a[0] / na];
                        fb.m = 1;
                    }
                }
            }
            self.gn_basis[k] = fb;
        }
        // 2. Backward Riccati recursion on the reduced inputs w_k, on the state augmented by the
        //    previous input, z_k = [χ_k, v_{k−1}] (NZ = 5), so that the input-rate term of the smooth
        //    formulation, ‖v_k − v_{k−1}‖²_W/δ, is a stage cost of (z_k, v_k): z_{k+1} = [F(χ_k, v_k), v_k],
        //    δz_0 = 0 (χ̂ and the applied input are data). With W = 0 the added rows and columns stay
        //    zero and the recursion is the plain one on χ.
        const NZ: usize = 5;
        let xn = self.states[n];
        let mut pm = [[0.0; NZ]; NZ];
        let mut pv = [0.0; NZ];
        for i in 0..3 {
            pm[i][i] = 2.0 * o.p[i];
            pv[i] = 2.0 * o.p[i] * xn[i];
        }
        let inc_on = o.inc != [0.0; 2];
        for k in (0..n).rev() {
            let s = &self.sens[k];
            let mut a = [[0.0; NZ]; NZ];
            let mut bm = [[0.0; 2]; NZ];
            for i in 0..3 {
                for j in 0..3 {
                    a[i][j] = s[5 * i + j];
                }
                bm[i] = [s[5 * i + 3], s[5 * i + 4]];
            }
            bm[3][0] = 1.0;
            bm[4][1] = 1.0;
            let x = self.states[k];
            let v = [self.u[2 * k], self.u[2 * k + 1]];
            let vr = o.vref(prob.psid_dot[k], p);
            // Stage Hessian (Gauss–Newton) and gradient.
            let mut hxx = [[0.0; NZ]; NZ];
            let mut hvv = [[0.0; 2]; 2];
            let mut hvx = [[0.0; NZ]; 2];
            let mut q = [0.0; NZ];
            let mut r = [0.0; 2];
            for i in 0..3 {
                hxx[i][i] = 2.0 * o.dt * o.q[i];
                q[i] = 2.0 * o.dt * o.q[i] * x[i];
            }
            for i in 0..2 {
                hvv[i][i] = 2.0 * o.dt * o.r[i];
                r[i] = 2.0 * o.dt * o.r[i] * (v[i] - vr[i]);
            }
            if inc_on {
                // Input rate v − p with p = v_{k−1} (rows 3–4 of z), where that input exists.
                let before = if k >= 1 {
                    Some([self.u[2 * k - 2], self.u[2 * k - 1]])
                } else {
                    prob.prev_inputs.first().copied()
                };
                if let Some(pr) = before {
                    for i in 0..2 {
                        let c = 2.0 * o.inc[i] / o.dt;
                        let d = c * (v[i] - pr[i]);
                        hvv[i][i] += c;
                        hxx[3 + i][3 + i] += c;
                        hvx[i][3 + i] -= c;
                        r[i] += d;
                        q[3 + i] -= d;
                    }
                }
            }
            if k >= 1 && o.clf == ClfMode::All {
                let (g, dg) = clf_g(&x, v, p);
                if g > 0.0 {
                    let c = 2.0 * o.dt * o.rho;
                    for i in 0..3 {
                        q[i] += c * g * dg[i];
                        for j in 0..3 {
                            hxx[i][j] += c * dg[i] * dg[j];
                        }
                    }
                    for i in 0..2 {
                        r[i] += c * g * dg[3 + i];
                        for j in 0..2 {
                            hvv[i][j] += c * dg[3 + i] * dg[3 + j];
                        }
                        for j in 0..3 {
                            hvx[i][j] += c * dg[3 + i] * dg[j];
                        }
                    }
                }
            }
            // Fixed part of the step c = ū_k − u_k and its effect e = B c on the next state.
            let cst = [self.ubar[2 * k] - v[0], self.ubar[2 * k + 1] - v[1]];
            let mut pe = pv;
            for i in 0..NZ {
                for j in 0..NZ {
                    pe[i] += pm[i][j] * (bm[j][0] * cst[0] + bm[j][1] * cst[1]);
                }
            }
            // P A (NZ×NZ), P B (NZ×2).
            let mut pa = [[0.0; NZ]; NZ];
            let mut pb = [[0.0; 2]; NZ];
            for i in 0..NZ {
                for j in 0..NZ {
                    pa[i][j] = (0..NZ).map(|l| pm[i][l] * a[l][j]).sum();
                }
                for j in 0..2 {
                    pb[i][j] = (0..NZ).map(|l| pm[i][l] * bm[l][j]).sum();
                }
            }
            let mut qxx = hxx;
            let mut qx = q;
            for i in 0..NZ {
                for j in 0..NZ {
                    qxx[i][j] += (0..NZ).map(|l| a[l][i] * pa[l][j]).sum::<f64>();
                }
                qx[i] += hvx[0][i] * cst[0]
                    + hvx[1][i] * cst[1]
                    + (0..NZ).map(|l| a[l][i] * pe[l]).sum::<f64>();
            }
            let mut gvx = hvx;
            let mut gvv = hvv;
            let mut gv = r;
            for i in 0..2 {
                for j in 0..NZ {
                    gvx[i][j] += (0..NZ).map(|l| bm[l][i] * pa[l][j]).sum::<f64>();
                }
                for j in 0..2 {
                    gvv[i][j] += (0..NZ).map(|l| bm[l][i] * pb[l][j]).sum::<f64>();
                }
                gv[i] += hvv[i][0] * cst[0]
                    + hvv[i][1] * cst[1]
                    + (0..NZ).map(|l| bm[l][i] * pe[l]).sum::<f64>();
            }
            // Reduce onto the free basis: Qwx = Zᵀ Gvx, Qww = Zᵀ Gvv Z, qw = Zᵀ gv.
            let fb = self.gn_basis[k];
            let mut qwx = [[0.0; NZ]; 2];
            let mut qww = [[0.0; 2]; 2];
            let mut qw = [0.0; 2];
            for c in 0..fb.m {
                let z = fb.z[c];
                for j in 0..NZ {
                    qwx[c][j] = z[0] * gvx[0][j] + z[1] * gvx[1][j];
                }
                qw[c] = z[0] * gv[0] + z[1] * gv[1];
                for c2 in 0..fb.m {
                    let z2 = fb.z[c2];
                    qww[c][c2] = z[0] * (gvv[0][0] * z2[0] + gvv[0][1] * z2[1])
                        + z[1] * (gvv[1][0] * z2[0] + gvv[1][1] * z2[1]);
                }
            }
            // K = −Qww⁻¹ Qwx, k = −Qww⁻¹ qw (m ≤ 2: explicit inverse; Qww ≥ 2δR ≻ 0).
            let mut inv = [[0.0; 2]; 2];
            match fb.m {
                1 => {
                    if qww[0][0].is_nan() || qww[0][0] <= 0.0 {
                        return false;
                    }
                    inv[0][0] = 1.0 / qww[0][0];
                }
                2 => {
                    let det = qww[0][0] * qww[1][1] - qww[0][1] * qww[1][0];
                    if !(det > 0.0 && qww[0][0] > 0.0) {
                        return false;
                    }
                    inv = [
                        [qww[1][1] / det, -qww[0][1] / det],
                        [-qww[1][0] / det, qww[0][0] / det],
                    ];
                }
                _ => {}
            }
            let mut kg = [[0.0; NZ]; 2];
            let mut kf = [0.0; 2];
            for c in 0..fb.m {
                for j in 0..NZ {
                    kg[c][j] = -(inv[c][0] * qwx[0][j] + inv[c][1] * qwx[1][j]);
                }
                kf[c] = -(inv[c][0] * qw[0] + inv[c][1] * qw[1]);
            }
            self.gn_gain[k] = kg;
            self.gn_ff[k] = kf;
            // P_k = Qxx + Qwxᵀ K, p_k = qx + Qwxᵀ k (symmetrised against rounding).
            for i in 0..NZ {
                for j in 0..NZ {
                    pm[i][j] = qxx[i][j] + qwx[0][i] * kg[0][j] + qwx[1][i] * kg[1][j];
                }
                pv[i] = qx[i] + qwx[0][i] * kf[0] + qwx[1][i] * kf[1];
            }
            for i in 0..NZ {
                for j in 0..i {
                    let m = 0.5 * (pm[i][j] + pm[j][i]);
                    pm[i][j] = m;
                    pm[j][i] = m;
                }
            }
        }
        // 3. Forward pass: δz_0 = 0, δv_k = c_k + Z_k (K_k δz_k + k_k), δz_{k+1} = [A δχ + B δv, δv].
        let mut dz = [0.0; NZ];
        for k in 0..n {
            let fb = self.gn_basis[k];
            let (kg, kf) = (self.gn_gain[k], self.gn_ff[k]);
            let mut dv = [
                self.ubar[2 * k] - self.u[2 * k],
                self.ubar[2 * k + 1] - self.u[2 * k + 1],
            ];
            for c in 0..fb.m {
                let w = (0..NZ).map(|j| kg[c][j] * dz[j]).sum::<f64>() + kf[c];
                dv[0] += fb.z[c][0] * w;
                dv[1] += fb.z[c][1] * w;
            }
            if !(dv[0].is_finite() && dv[1].is_finite()) {
                return false;
            }
            self.d[2 * k] = dv[0];
            self.d[2 * k + 1] = dv[1];
            let s = &self.sens[k];
            let mut nz = [0.0; NZ];
            for (i, nzi) in nz.iter_mut().enumerate().take(3) {
                *nzi = s[5 * i] * dz[0]
                    + s[5 * i + 1] * dz[1]
                    + s[5 * i + 2] * dz[2]
                    + s[5 * i + 3] * dv[0]
                    + s[5 * i + 4] * dv[1];
            }
            nz[3] = dv[0];
            nz[4] = dv[1];
            dz = nz;
        }
        true
    }
}

#[inline]
fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

#[inline]
fn inf_norm(a: &[f64]) -> f64 {
    a.iter().fold(0.0, |m, v| m.max(v.abs()))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::Rng;
    use crate::solver::OcpParams;
    use nalgebra::{DMatrix, DVector};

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
            let half = clf_halfplane(&prob.chi0, &prob.params);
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
            assert!(solver.gn_direction(&prob, half, gamma));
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
        let half = clf_halfplane(&prob.chi0, &prob.params);
        let (mut ubar, mut r) = (vec![0.0; 2 * n], vec![0.0; 2 * n]);
        solver.forward_backward(&u, &g, gamma, &mut ubar, &mut r, &prob, half);
        let fixed_point = inf_norm(&r) / gamma;
        assert!(fixed_point < 1e-5, "{fixed_point}");
    }
}
