//! The LNMPC optimal control problem (paper Eq. 39 on the error dynamics Eq. 36) and its solver.
//!
//! # The problem
//! State `χ = [x_e, y_e, ψ_e]`, input `v = [u, r]`, `N` stages of length δ, inputs piecewise constant,
//! one classical RK4 step per stage ([`ocp`]):
//!
//! ```text
//! ẋ_e =  r y_e + U_d cos ψ_e − u                                   (36a, with U ≈ u, Remark 7)
//! ẏ_e = −r x_e + U_d sin ψ_e − E_x r                               (36b)
//! ψ̇_e = ψ̇_d(τ) − r                                                 (36c)
//! J   = Σ_{k=0}^{N−1} δ (χ_kᵀ Q χ_k + (v_k − v_ref,k)ᵀ R (v_k − v_ref,k)) + χ_Nᵀ P χ_N     (39a)
//! v_k ∈ 𝒰 = [u_min, u_max] × [r_min, r_max]                        (39d)
//! g(χ, v) = x_e (u_h − u) + y_e E_x (r_h − r) ≤ 0                  (39e, docs/design/ocp.md)
//! ```
//!
//! `ψ̇_d(τ)` is given per stage (the caller evaluates the path with ζ advancing at `U_d`, Eq. 8);
//! β̂ is held over the horizon. `v_ref = 0` for [`CostForm::Paper`] and `[U_d, ψ̇_d,k]` for
//! [`CostForm::Deviation`]. `(u_h, r_h)` is the auxiliary law (43) clipped into the box
//! ([`crate::auxiliary::LyapunovGains::clipped`]); `g ≤ 0` says `V̇₁(χ, v) ≤ V̇₁(χ, h(χ))` for
//! `V₁ = ½(x_e² + y_e²)` (Eq. 40). At stage 0 it is linear in `(u₀, r₀)` and `h(χ̂)` satisfies it, so the
//! problem is always feasible ([`ClfMode::First`], the default). [`ClfMode::All`] imposes it at every
//! stage; there `χ_k` depends on the inputs and `h` is clipped, so the constraint is non-smooth and
//! non-convex: it is **softened** for `k ≥ 1` by the penalty `δ·ρ·max(0, g_k)²` (`ρ` =
//! [`LnmpcSettings::clf_soft_weight`]) and kept hard at `k = 0`. Experimental (`docs/design/ocp.md`: IPOPT finds
//! distinct local minima in about one state in five).
//!
//! # The solver: PANOC on the single-shooting problem ([`panoc`])
//! The decision variable is the input sequence `U ∈ ℝ^{2N}`; the states are eliminated by the forward
//! RK4 rollout, the gradient `∇J(U)` is exact (RK4 sensitivities and one adjoint sweep, O(N)). The
//! feasible set is a product of 2-D sets: the box for `k ≥ 1` and box ∩ CLF half-plane at `k = 0`, whose
//! Euclidean projection is exact and cheap. That is the setting of PANOC (Stella, Themelis, Sopasakis &
//! Patrinos 2017, "A simple and efficient algorithm for nonlinear model predictive control", CDC;
//! Sopasakis, Fresk & Patrinos 2020, OpEn): projected-gradient steps globalised by the
//! forward–backward envelope, accelerated by quasi-Newton directions. Here the direction is a
//! structured Newton step on the inputs the projection leaves free, by one Riccati recursion on the
//! RK4 sensitivities (Pas, Themelis & Patrinos 2022, "Gauss–Newton meets PANOC", with the
//! second-order term of the dynamics added to their Gauss–Newton model), and the warm start is the
//! shifted previous solution corrected to first order for the measured state: a closed-loop step
//! of the paper's presets takes 2 iterations (≈ 8 passes over the horizon) instead of the ≈ 45 of
//! L-BFGS alone, and [`SolverMode::Rti`] one step (3 passes; `docs/solver.md`). Why this and not
//! the alternatives (measured facts in `docs/solver.md`):
//! - Gauss–Newton SQP converges slowly far from the path (≈ 130 iterations at |x_e|, |y_e| ≈ 10 m):
//!   the bilinear `r·x_e`, `r·y_e` terms dominate the small input weight, so the GN Hessian is poor.
//!   Inside PANOC a poor direction only costs line-search cuts (after 15 of them in a solve the
//!   solve continues with L-BFGS), and the second-order term of the dynamics, which the GN model
//!   drops, is what the Newton variant adds: far from the path 6–9 iterations instead of 50–77.
//! - The CLF binds almost always far from the path, with three active constraints on two variables
//!   (degenerate multipliers). A projection handles that exactly; an interior-point QP struggles with
//!   degenerate vertices.
//! - One iteration is a few O(N) passes (≈ 5 µs each for N = 50), so a real-time iteration mode
//!   ([`SolverMode::Rti`]: a fixed, small number of steps from the warm start) is cheap, and the
//!   iterate is always feasible: every returned input lies in the box and
//!   satisfies the stage-0 CLF constraint *by construction*, whatever the iteration count.
//! - optimization_engine (the maintained PANOC crate) was measured at 0.35 ms median but 1.4 ms p90
//!   warm (`docs/design/ocp.md`), too close to the 2 ms p99 bar and with a generic, allocation-per-call
//!   interface; the kernel here is the same algorithm specialised to nx = 3, nu = 2 with the
//!   workspace allocated once.
//!
//! Status ([`SolverStatus`]) is kept apart from errors ([`OcpError`], bad input only).

pub mod ocp;
pub mod panoc;

pub use ocp::{OcpParams, OcpProblem};
pub use panoc::{InitialGuess, LnmpcSolver, SolveOutcome, SolveWork};

use crate::ConfigError;
use thiserror::Error;

/// Which input the control-effort term penalises.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "kebab-case"))]
pub enum CostForm {
    /// Raw input `‖v‖²_R` (paper Eq. 39a; the paper preset).
    #[default]
    Paper,
    /// Deviation from the steady input, `‖v − [U_d, ψ̇_d]‖²_R` (`docs/design/modelling.md` §5).
    Deviation,
}

/// Which optimal control problem the LNMPC solves.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "kebab-case"))]
pub enum Formulation {
    /// Paper Eq. (39) exactly: the options of the smooth formulation are ignored.
    Paper,
    /// Eq. (39) with two more cost terms and a better-conditioned stage-0 constraint, which make
    /// the applied input a smooth function of the state (`docs/solver.md`, "The smooth
    /// formulation"): the input-rate penalty [`LnmpcSettings::increment_weight`] (reaching back to
    /// the previously applied input), the state weight [`LnmpcSettings::added_q_diag`] added to Q;
    /// the hard CLF constraint (39e) against `h` clipped into a box inset by
    /// [`LnmpcSettings::clf_reference_margin`], with the slack [`LnmpcSettings::clf_slack`]; and the
    /// first input within [`LnmpcSettings::input_rate_limit`]·δ of the applied one. The default of
    /// a scenario's `[guidance.lnmpc]`.
    #[default]
    Smooth,
}

/// How the LNMPC's prediction carries the vehicle's sideslip (a guidance-law choice: the OCP is the
/// same, the law gives it different data; [`crate::guidance::drift`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "kebab-case"))]
pub enum SideslipPrediction {
    /// The observer's β̂ as an angle to the heading, held over the horizon: `ψ_e = γ_d − β̂ − ψ`
    /// (Eqs. 21, 36), the paper's model.
    Angle,
    /// The measured ground sway as a drift velocity held in NED: (36) with `U_d → W`,
    /// `ψ_e → γ_w − ψ`, `ψ̇_d → γ̇_w` ([`crate::guidance::drift`]), exact at the first stage;
    /// the observer's β̂ is not used. Needs a ground-velocity measurement (without one the system's
    /// velocity is the commanded `[u_ref, 0]`, the drift 0, and there is no sideslip compensation:
    /// choose `angle` there). The default of the smooth formulation.
    #[default]
    Drift,
}

/// Where the CLF constraint (39e) is imposed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "kebab-case"))]
pub enum ClfMode {
    /// At the first stage only, hard (default; Lyapunov-based MPC, "CLF-0" of Grandia et al. 2020).
    #[default]
    First,
    /// Hard at stage 0 and softened (quadratic penalty) at every later stage. Experimental.
    All,
    /// No CLF constraint.
    Off,
}

/// Converged (iterate to tolerance) or real-time iteration (a fixed number of iterations).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "kebab-case"))]
pub enum SolverMode {
    /// Iterate until the fixed-point residual is below [`LnmpcSettings::tolerance`] (or the limits hit).
    #[default]
    Converged,
    /// Real-time iteration: [`LnmpcSettings::rti_iterations`] Gauss–Newton steps from the shifted
    /// and first-order corrected warm start, each projected onto the feasible set, with a cost test
    /// instead of a line search, and no convergence test (`docs/solver.md`, "Modes"). A fixed amount
    /// of work per step: one gradient pass, one Riccati recursion and one cost pass per iteration
    /// when the full step passes its test.
    Rti,
}

/// Fault injection, a **test hook**: makes the solver report a failure so that tests (and reliability
/// studies) can check that the guidance law applies and counts its fallback. Never set in normal use.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "kebab-case"))]
pub enum FaultInjection {
    /// No fault (default).
    #[default]
    None,
    /// Report [`SolverStatus::NumericalFailure`].
    NumericalFailure,
    /// Report [`SolverStatus::TimeOut`].
    TimeOut,
    /// Return a NaN first input with status converged (the law must catch it).
    NanOutput,
}

/// Settings of the LNMPC (the `[guidance.lnmpc]` section of a scenario file).
///
/// The problem data that other sections own (input box, `U_d`, `E_x`, the gains `k₁`, `k₂` of Eq. 43)
/// come in through [`OcpParams`].
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields, default))]
pub struct LnmpcSettings {
    /// Which problem: the paper's Eq. (39) exactly, or the smooth formulation. Default `smooth`
    /// ([`LnmpcSettings::paper`] gives the paper's).
    pub formulation: Formulation,
    /// Smooth formulation only: weights `[w_u, w_r]` of the input-rate penalty
    /// `Σ_k ‖v_k − v_{k−1}‖²_W / δ` (`v_{−1}` the previously applied input, when there is one), i.e.
    /// `∫ v̇ᵀ W v̇ dt` of the piecewise-constant inputs; units s²·(cost)/(input unit)². Each ≥ 0.
    /// Default [20, 1] (measured in `docs/solver.md`).
    pub increment_weight: [f64; 2],
    /// Smooth formulation only: added to [`LnmpcSettings::q_diag`] (weights of x_e, y_e, ψ_e), each
    /// ≥ 0. The input-rate penalty slows the law down; a stiffer tracking weight gives the bandwidth
    /// back (`docs/solver.md`). Default [75, 75, 0], i.e. Q = diag(80, 80, 8) with the paper's q_diag.
    pub added_q_diag: [f64; 3],
    /// Smooth formulation only: the CLF constraint (39e) compares against the auxiliary law (43)
    /// clipped into the input box **inset** on every side by these fractions `[m_u, m_r]` of each
    /// input's range (u by `m_u·(u_max − u_min)`, r by `m_r·(r_max − r_min)`), each in [0, 0.45];
    /// the inputs themselves keep the whole box (39d). With `h` strictly inside the box the stage-0
    /// feasible set moves continuously with the state; with `h` on the box's edge (its yaw rate
    /// saturated, as under strong currents) the set jumps from `u₀ ≤ u_h` to `u₀ ≥ u_h` when x_e
    /// changes sign (`docs/solver.md`, "Strong currents"). Default [0, 0.1]: the surge reference
    /// keeps the whole box, where a strong head current needs its top.
    pub clf_reference_margin: [f64; 2],
    /// Smooth formulation only: slack ε of the stage-0 CLF constraint, `V̇₁(v₀) ≤ V̇₁(h) + ε`
    /// (m²/s, V₁ = ½(x_e² + y_e²)), in [0, 1]. The constraint's line lies ε/‖(x_e, E_x y_e)‖ from `h`,
    /// so it fades out within a few centimetres of the path, where its normal turns with the error's
    /// direction; away from the path it binds as (39e). Default 0.01 (`docs/solver.md`).
    pub clf_slack: f64,
    /// Smooth formulation only: the largest rate of change `[u̇, ṙ]` (m/s², rad/s²) of the
    /// commands; the first input stays within `δ` times this of the applied one (a box at stage 0:
    /// the projection stays exact, and the CLF reference is clipped into it so that the problem
    /// stays feasible). Each > 0. Omitted (the default): in a scenario, the vehicle's full-thrust
    /// accelerations `τ_X,max/m11`, `τ_N,max/m33` (Blucy: 0.41 m/s², 0.8 rad/s²), filled in when the
    /// law is built; elsewhere (`vrpg ocp`) no limit.
    #[cfg_attr(
        feature = "serde",
        serde(default, skip_serializing_if = "Option::is_none")
    )]
    pub input_rate_limit: Option<[f64; 2]>,
    /// Smooth formulation only: how the prediction carries the sideslip. Default `drift` (the
    /// measured ground sway held in NED, `docs/solver.md`, "Sideslip as a drift"); `angle` is the
    /// paper's β̂ held relative to the heading (what the paper's formulation always uses).
    pub sideslip_prediction: SideslipPrediction,
    /// Cost form. Default `paper`.
    pub cost_form: CostForm,
    /// CLF constraint placement. Default `first`.
    pub clf: ClfMode,
    /// Horizon length N (stages), in [1, 1000]. Default 50 (T_p = 5 s, paper §6.1).
    pub horizon_steps: usize,
    /// Prediction step δ (s), in (0, 10]. Default 0.1 (paper §6.1). The warm start shifts by one stage
    /// per guidance step, which matches when δ equals the guidance period.
    pub dt: f64,
    /// Diagonal of Q (weights of x_e, y_e, ψ_e), each ≥ 0. Default [5, 5, 8] (paper §6.1).
    pub q_diag: [f64; 3],
    /// Diagonal of R (weights of u, r), each > 0. Default [1.2, 1.2] (paper §6.1).
    pub r_diag: [f64; 2],
    /// Diagonal of the terminal weight P (not δ-weighted), each ≥ 0; none by default (the paper
    /// mentions P and never gives it).
    pub terminal_diag: Option<[f64; 3]>,
    /// Penalty weight ρ of the softened CLF constraint at stages k ≥ 1 (`clf = "all"` only), > 0.
    /// Default 1000.
    pub clf_soft_weight: f64,
    /// Converged or RTI. Default `converged`.
    pub mode: SolverMode,
    /// Termination tolerance on the fixed-point residual `‖U − Π(U − γ∇J)‖∞ / γ` (the projected
    /// gradient, units of J per unit input), in (0, 1]. Default 1e-6.
    pub tolerance: f64,
    /// Iteration limit in `converged` mode, in [1, 100000]. Default 500. With the time budget, the
    /// deterministic bound on a solve's work: at most `2 + 5·max_iterations` gradient passes,
    /// `max_iterations + 62` cost passes and `max_iterations` Riccati recursions
    /// (`docs/solver.md`, "Worst case per step"); the closed loops of the paper's presets need at
    /// most 9 iterations (2 after the transient).
    pub max_iterations: u32,
    /// Gauss–Newton steps per guidance step in `rti` mode, in [1, 1000]. Default 1 (measured
    /// against 2 and 3 in `docs/solver.md`: the same tracking and chatter index as `converged`).
    pub rti_iterations: u32,
    /// Wall-time budget per solve (µs), > 0. The solve checks it before every pass after the first
    /// few, and past it stops with `TimeOut` (the guidance law then falls back to the auxiliary law),
    /// so a solve takes at most the budget plus one iteration's unit of work (a Riccati recursion,
    /// a gradient pass and a cost pass, ≈ 10 µs on the benchmark machine; `docs/solver.md`, "Worst
    /// case per step"). Default none (omit the key): in simulation a wall-clock budget makes the
    /// trajectory depend on the machine's load, so a seed would no longer fix the result;
    /// `max_iterations` is the deterministic budget there. On a vehicle set it, e.g. 20000 (20 % of
    /// δ = 0.1 s).
    #[cfg_attr(
        feature = "serde",
        serde(default, skip_serializing_if = "Option::is_none")
    )]
    pub time_budget_us: Option<f64>,
    /// Warm start from the shifted previous solution (else cold start from the auxiliary-law
    /// rollout every step). Default true.
    pub warm_start: bool,
    /// L-BFGS memory, in [1, 100]. Default 20.
    pub lbfgs_memory: usize,
    /// Experimental: a warm start also keeps the quasi-Newton pairs (shifted by one stage). Default
    /// false (measured slower on the paper's closed loop when L-BFGS was the direction). A warm start
    /// always keeps the previous solve's Lipschitz estimate (with Gauss–Newton directions the step
    /// size only decides the active set, and this saves two passes per solve; `docs/solver.md`).
    pub lbfgs_warm: bool,
    /// Test hook: inject a solver fault every `fault_every` steps. Default none.
    pub fault: FaultInjection,
    /// Period (in solves, ≥ 1) of the injected fault. Default 1 (every solve).
    pub fault_every: u32,
}

impl Default for LnmpcSettings {
    fn default() -> Self {
        Self {
            formulation: Formulation::Smooth,
            increment_weight: [20.0, 1.0],
            added_q_diag: [75.0, 75.0, 0.0],
            clf_reference_margin: [0.0, 0.1],
            clf_slack: 0.01,
            input_rate_limit: None,
            sideslip_prediction: SideslipPrediction::Drift,
            cost_form: CostForm::Paper,
            clf: ClfMode::First,
            horizon_steps: 50,
            dt: 0.1,
            q_diag: [5.0, 5.0, 8.0],
            r_diag: [1.2, 1.2],
            terminal_diag: None,
            clf_soft_weight: 1000.0,
            mode: SolverMode::Converged,
            tolerance: 1e-6,
            max_iterations: 500,
            rti_iterations: 1,
            time_budget_us: None,
            warm_start: true,
            lbfgs_memory: 20,
            lbfgs_warm: false,
            fault: FaultInjection::None,
            fault_every: 1,
        }
    }
}

impl LnmpcSettings {
    /// The paper's problem, Eq. (39) with the §6.1 settings: [`Default`] with
    /// `formulation = paper`.
    pub fn paper() -> Self {
        Self {
            formulation: Formulation::Paper,
            ..Self::default()
        }
    }

    /// Whether the law predicts the sideslip as a drift held in NED: the smooth formulation with
    /// [`SideslipPrediction::Drift`] (the paper's formulation always holds the angle β̂).
    pub fn predicts_drift(&self) -> bool {
        self.formulation == Formulation::Smooth
            && self.sideslip_prediction == SideslipPrediction::Drift
    }

    /// Check every field; the error names the field (`guidance.lnmpc.*`) and its range.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let f = |n: &str| format!("guidance.lnmpc.{n}");
        ConfigError::require_in_range(&f("horizon_steps"), self.horizon_steps as f64, 1.0, 1000.0)?;
        ConfigError::require_in_range_unit(&f("dt"), self.dt, f64::MIN_POSITIVE, 10.0, "s")?;
        for (i, q) in self.q_diag.iter().enumerate() {
            ConfigError::require_in_range(&f(&format!("q_diag[{i}]")), *q, 0.0, 1e12)?;
        }
        for (i, r) in self.r_diag.iter().enumerate() {
            if !(r.is_finite() && *r > 0.0 && *r <= 1e12) {
                return Err(ConfigError::OutOfRange {
                    field: f(&format!("r_diag[{i}]")),
                    value: *r,
                    allowed: "(0, 1e12]".into(),
                });
            }
        }
        if let Some(p) = self.terminal_diag {
            for (i, v) in p.iter().enumerate() {
                ConfigError::require_in_range(&f(&format!("terminal_diag[{i}]")), *v, 0.0, 1e12)?;
            }
        }
        for (i, w) in self.increment_weight.iter().enumerate() {
            ConfigError::require_in_range(&f(&format!("increment_weight[{i}]")), *w, 0.0, 1e12)?;
        }
        for (i, q) in self.added_q_diag.iter().enumerate() {
            ConfigError::require_in_range(&f(&format!("added_q_diag[{i}]")), *q, 0.0, 1e12)?;
        }
        for (i, m) in self.clf_reference_margin.iter().enumerate() {
            ConfigError::require_in_range(
                &f(&format!("clf_reference_margin[{i}]")),
                *m,
                0.0,
                0.45,
            )?;
        }
        ConfigError::require_in_range_unit(&f("clf_slack"), self.clf_slack, 0.0, 1.0, "m²/s")?;
        if let Some(l) = self.input_rate_limit {
            for (i, (v, unit)) in l.iter().zip(["m/s²", "rad/s²"]).enumerate() {
                ConfigError::require_in_range_unit(
                    &f(&format!("input_rate_limit[{i}]")),
                    *v,
                    1e-9,
                    1e6,
                    unit,
                )?;
            }
        }
        ConfigError::require_in_range(&f("clf_soft_weight"), self.clf_soft_weight, 1e-12, 1e12)?;
        ConfigError::require_in_range(&f("tolerance"), self.tolerance, 1e-15, 1.0)?;
        ConfigError::require_in_range(&f("max_iterations"), self.max_iterations as f64, 1.0, 1e5)?;
        ConfigError::require_in_range(&f("rti_iterations"), self.rti_iterations as f64, 1.0, 1e3)?;
        if let Some(b) = self.time_budget_us {
            ConfigError::require_in_range(&f("time_budget_us"), b, 1e-3, 1e12)?;
        }
        ConfigError::require_in_range(&f("lbfgs_memory"), self.lbfgs_memory as f64, 1.0, 100.0)?;
        ConfigError::require_in_range(&f("fault_every"), self.fault_every as f64, 1.0, 1e12)?;
        Ok(())
    }
}

/// How a solve ended. Not an error: every status comes with a feasible input sequence (in the box,
/// stage-0 CLF satisfied) except `NumericalFailure`, whose inputs must not be used.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "kebab-case"))]
pub enum SolverStatus {
    /// Fixed-point residual below the tolerance.
    #[default]
    Converged,
    /// Iteration limit reached (in `rti` mode: the fixed iteration count, the normal outcome).
    MaxIterations,
    /// Wall-time budget exceeded.
    TimeOut,
    /// A non-finite value appeared (cost, gradient or step size).
    NumericalFailure,
}

impl SolverStatus {
    /// The code the guidance layer stores in `GuidanceReport::status`: 0 converged, 1 max-iterations,
    /// 2 time-out, 3 numerical failure.
    pub fn code(self) -> u8 {
        match self {
            SolverStatus::Converged => 0,
            SolverStatus::MaxIterations => 1,
            SolverStatus::TimeOut => 2,
            SolverStatus::NumericalFailure => 3,
        }
    }

    /// Lower-case name as in JSON output.
    pub fn as_str(self) -> &'static str {
        match self {
            SolverStatus::Converged => "converged",
            SolverStatus::MaxIterations => "max-iterations",
            SolverStatus::TimeOut => "time-out",
            SolverStatus::NumericalFailure => "numerical-failure",
        }
    }
}

/// Bad input to a solve (not a solver outcome).
#[derive(Debug, Clone, PartialEq, Error)]
pub enum OcpError {
    /// The initial state is not finite.
    #[error("initial state {0:?} is not finite")]
    NonFiniteState([f64; 3]),
    /// The previous input (smooth formulation's increment penalty) is not finite.
    #[error("prev_inputs: {0:?} is not finite")]
    NonFinitePrevInput([f64; 2]),
    /// The ψ̇_d slice has the wrong length or a non-finite entry.
    #[error("psid_dot: expected {expected} finite values (one per stage), got {got}")]
    BadPsidDot {
        /// N.
        expected: usize,
        /// Length given (or index of the first non-finite value).
        got: usize,
    },
    /// A given initial guess has the wrong length or non-finite entries.
    #[error("initial guess: expected {expected} finite inputs, got {got}")]
    BadGuess {
        /// N.
        expected: usize,
        /// Length given.
        got: usize,
    },
    /// Problem parameters out of range.
    #[error(transparent)]
    Config(#[from] ConfigError),
}
