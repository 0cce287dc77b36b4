//! The OCP tool (`vrpg ocp`, `vrp_guidance.solve_ocp` in Python): solve the LNMPC optimal control problem (paper Eq. 39) at given states and print or write
//! the solutions as JSON, to look at the optimiser directly and for cross-checks with other solvers.
//!
//! Input: `{"settings": {...}, "psid_dot": 0.0167 | [w_0, …, w_{N−1}], "states": [[x_e, y_e, ψ_e], …]}`.
//! `settings` takes the keys of the scenario file's `[guidance.lnmpc]` section plus the problem data
//! other sections own (`u_min`, `u_max`, `r_min`, `r_max`, `k1`, `k2`, `ud`, `ex`); all optional,
//! defaults as in the paper preset. Each state is solved from the solver's cold start
//! ([`InitialGuess::Cold`]: the auxiliary-law rollout, and where its solution stops also the steady
//! input and zero input, the best kept).
//! The format, with every key's unit, default and range and a checked example, is `docs/ocp-json.md`.
//! Output: `{"settings": {every key resolved}, "solutions": [{"state", "first_input", "cost", "inputs", "status", "iterations",
//! "solve_time_us", "clf_active", "residual", "predicted_states"}, …]}`; the cost is the δ-weighted
//! objective of Eq. (39a) (plus the terminal and soft-CLF terms when set).

use crate::bail;
use crate::error::Result;
use serde::{Deserialize, Serialize};
use vrp_guidance::guidance::{InputBox, LyapunovGains};
use vrp_guidance::solver::{
    ClfMode, CostForm, Formulation, InitialGuess, LnmpcSettings, LnmpcSolver, OcpParams,
    OcpProblem, SolverMode,
};

/// `settings` of the input file; every key optional (`docs/ocp-json.md` lists units, ranges and
/// defaults). The output's `settings` is the same structure with every key resolved.
#[derive(Debug, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct OcpSettingsInput {
    /// `paper` | `smooth`; default `paper` here (Eq. 39 exactly), unlike a scenario's
    /// `[guidance.lnmpc]`, whose default is `smooth`.
    pub formulation: Option<Formulation>,
    /// Input-rate weights (smooth formulation).
    pub increment_weight: Option<[f64; 2]>,
    /// State weight added to `q_diag` (smooth formulation).
    pub added_q_diag: Option<[f64; 3]>,
    /// Inset `[m_u, m_r]` of the CLF reference's box, fractions of the input ranges (smooth formulation).
    pub clf_reference_margin: Option<[f64; 2]>,
    /// Slack ε of the stage-0 CLF constraint, m²/s (smooth formulation).
    pub clf_slack: Option<f64>,
    /// Rate limit `[u̇, ṙ]` of the commands, m/s² and rad/s² (smooth formulation; with
    /// `prev_inputs`); none: no limit.
    pub input_rate_limit: Option<[f64; 2]>,
    /// `paper` | `deviation`.
    pub cost_form: Option<CostForm>,
    /// `first` | `all` | `off`.
    pub clf: Option<ClfMode>,
    /// N.
    pub horizon_steps: Option<usize>,
    /// δ (s).
    pub dt: Option<f64>,
    /// diag Q.
    pub q_diag: Option<[f64; 3]>,
    /// diag R.
    pub r_diag: Option<[f64; 2]>,
    /// diag P.
    pub terminal_diag: Option<[f64; 3]>,
    /// ρ of the softened CLF.
    pub clf_soft_weight: Option<f64>,
    /// `converged` | `rti`.
    pub mode: Option<SolverMode>,
    /// Fixed-point residual tolerance.
    pub tolerance: Option<f64>,
    /// Iteration limit (converged mode).
    pub max_iterations: Option<u32>,
    /// Iterations in rti mode.
    pub rti_iterations: Option<u32>,
    /// Time budget (µs).
    pub time_budget_us: Option<f64>,
    /// L-BFGS memory.
    pub lbfgs_memory: Option<usize>,
    /// Input box.
    pub u_min: Option<f64>,
    /// Input box.
    pub u_max: Option<f64>,
    /// Input box.
    pub r_min: Option<f64>,
    /// Input box.
    pub r_max: Option<f64>,
    /// Eq. (43) gain k₁.
    pub k1: Option<f64>,
    /// Eq. (43) gain k₂.
    pub k2: Option<f64>,
    /// U_d (m/s).
    pub ud: Option<f64>,
    /// E_x (m).
    pub ex: Option<f64>,
}

/// ψ̇_d: one number for every stage or one per stage.
#[derive(Debug, Deserialize)]
#[serde(untagged)]
pub enum PsidInput {
    /// Constant over the horizon.
    Constant(f64),
    /// Per stage (length N).
    PerStage(Vec<f64>),
}

/// The input file.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OcpInput {
    /// Settings.
    #[serde(default)]
    pub settings: OcpSettingsInput,
    /// ψ̇_d (rad/s). Default 0.
    #[serde(default)]
    pub psid_dot: Option<PsidInput>,
    /// The inputs `[u, r]` (m/s, rad/s) applied over the previous guidance periods, most recent
    /// first (at most 2 used), the same for every state: the smooth formulation's `v₋₁, v₋₂`.
    /// Default none.
    #[serde(default)]
    pub prev_inputs: Vec<[f64; 2]>,
    /// States `[x_e, y_e, ψ_e]`.
    pub states: Vec<[f64; 3]>,
}

/// One solution in the output.
#[derive(Debug, Serialize)]
pub struct OcpSolution {
    /// χ̂.
    pub state: [f64; 3],
    /// `[u₀, r₀]`.
    pub first_input: [f64; 2],
    /// Objective J.
    pub cost: f64,
    /// N inputs.
    pub inputs: Vec<[f64; 2]>,
    /// Solver status.
    pub status: String,
    /// Iterations.
    pub iterations: u32,
    /// Wall time (µs).
    pub solve_time_us: f64,
    /// Stage-0 CLF constraint active.
    pub clf_active: bool,
    /// Final fixed-point residual.
    pub residual: f64,
    /// χ_0 … χ_N.
    pub predicted_states: Vec<[f64; 3]>,
}

impl OcpSettingsInput {
    /// The solver settings and problem data these keys give, defaults filled in (the paper preset's
    /// `[guidance.lnmpc]`, `[input_box]`, `[guidance.lyapunov]` and `[reference]`), validated.
    pub fn resolve(&self) -> Result<(LnmpcSettings, OcpParams)> {
        let s = self;
        let d = LnmpcSettings::default();
        let settings = LnmpcSettings {
            formulation: s.formulation.unwrap_or(Formulation::Paper),
            increment_weight: s.increment_weight.unwrap_or(d.increment_weight),
            added_q_diag: s.added_q_diag.unwrap_or(d.added_q_diag),
            clf_reference_margin: s.clf_reference_margin.unwrap_or(d.clf_reference_margin),
            clf_slack: s.clf_slack.unwrap_or(d.clf_slack),
            input_rate_limit: s.input_rate_limit,
            cost_form: s.cost_form.unwrap_or(d.cost_form),
            clf: s.clf.unwrap_or(d.clf),
            horizon_steps: s.horizon_steps.unwrap_or(d.horizon_steps),
            dt: s.dt.unwrap_or(d.dt),
            q_diag: s.q_diag.unwrap_or(d.q_diag),
            r_diag: s.r_diag.unwrap_or(d.r_diag),
            terminal_diag: s.terminal_diag.or(d.terminal_diag),
            clf_soft_weight: s.clf_soft_weight.unwrap_or(d.clf_soft_weight),
            mode: s.mode.unwrap_or(d.mode),
            tolerance: s.tolerance.unwrap_or(d.tolerance),
            max_iterations: s.max_iterations.unwrap_or(d.max_iterations),
            rti_iterations: s.rti_iterations.unwrap_or(d.rti_iterations),
            time_budget_us: s.time_budget_us,
            lbfgs_memory: s.lbfgs_memory.unwrap_or(d.lbfgs_memory),
            ..d
        };
        let bd = InputBox::default();
        let gd = LyapunovGains::default();
        let pd = OcpParams::default();
        let params = OcpParams {
            ud: s.ud.unwrap_or(pd.ud),
            ex: s.ex.unwrap_or(pd.ex),
            input_box: InputBox {
                u_min: s.u_min.unwrap_or(bd.u_min),
                u_max: s.u_max.unwrap_or(bd.u_max),
                r_min: s.r_min.unwrap_or(bd.r_min),
                r_max: s.r_max.unwrap_or(bd.r_max),
            },
            gains: LyapunovGains {
                k1: s.k1.unwrap_or(gd.k1),
                k2: s.k2.unwrap_or(gd.k2),
            },
        };
        params.validate().map_err(|e| crate::invalid!("{e}"))?;
        settings.validate().map_err(|e| crate::invalid!("{e}"))?;
        Ok((settings, params))
    }

    /// Every key set: what [`Self::resolve`] used, in the input's own form (so an output's `settings`
    /// is a valid input that gives the same solutions).
    pub fn resolved(settings: &LnmpcSettings, params: &OcpParams) -> Self {
        Self {
            formulation: Some(settings.formulation),
            increment_weight: Some(settings.increment_weight),
            added_q_diag: Some(settings.added_q_diag),
            clf_reference_margin: Some(settings.clf_reference_margin),
            clf_slack: Some(settings.clf_slack),
            input_rate_limit: settings.input_rate_limit,
            cost_form: Some(settings.cost_form),
            clf: Some(settings.clf),
            horizon_steps: Some(settings.horizon_steps),
            dt: Some(settings.dt),
            q_diag: Some(settings.q_diag),
            r_diag: Some(settings.r_diag),
            terminal_diag: settings.terminal_diag,
            clf_soft_weight: Some(settings.clf_soft_weight),
            mode: Some(settings.mode),
            tolerance: Some(settings.tolerance),
            max_iterations: Some(settings.max_iterations),
            rti_iterations: Some(settings.rti_iterations),
            time_budget_us: settings.time_budget_us,
            lbfgs_memory: Some(settings.lbfgs_memory),
            u_min: Some(params.input_box.u_min),
            u_max: Some(params.input_box.u_max),
            r_min: Some(params.input_box.r_min),
            r_max: Some(params.input_box.r_max),
            k1: Some(params.gains.k1),
            k2: Some(params.gains.k2),
            ud: Some(params.ud),
            ex: Some(params.ex),
        }
    }
}

/// Solve every state of `input`.
pub fn solve_all(input: &OcpInput) -> Result<Vec<OcpSolution>> {
    let (settings, params) = input.settings.resolve()?;
    let n = settings.horizon_steps;
    let psid = match &input.psid_dot {
        None => vec![0.0; n],
        Some(PsidInput::Constant(w)) => vec![*w; n],
        Some(PsidInput::PerStage(v)) => {
            if v.len() != n {
                bail!("psid_dot has {} values; horizon_steps is {n}", v.len());
            }
            v.clone()
        }
    };
    check_work(input.states.len(), &settings)?;
    let mut solver = LnmpcSolver::new(settings).map_err(|e| crate::invalid!("{e}"))?;
    let mut out = Vec::with_capacity(input.states.len());
    for (i, chi0) in input.states.iter().enumerate() {
        let prob = OcpProblem {
            chi0: *chi0,
            psid_dot: &psid,
            params,
            prev_inputs: &input.prev_inputs,
        };
        let o = solver
            .solve(&prob, InitialGuess::Cold)
            .map_err(|e| crate::invalid!("states[{i}]: {e}"))?;
        out.push(OcpSolution {
            state: *chi0,
            first_input: o.first_input,
            cost: o.cost,
            inputs: solver.inputs().to_vec(),
            status: o.status.as_str().into(),
            iterations: o.iterations,
            solve_time_us: o.solve_time_us,
            clf_active: o.clf_active,
            residual: o.residual,
            predicted_states: solver.predicted_states().to_vec(),
        });
    }
    Ok(out)
}

/// Most states in one input.
pub const MAX_OCP_STATES: u64 = 100_000;
/// Most states × horizon steps × iterations (about 30 s of solving at worst).
pub const MAX_OCP_WORK: f64 = 5e7;

/// Refuse inputs above [`MAX_OCP_STATES`] states or whose states × horizon steps × iterations exceed
/// [`MAX_OCP_WORK`] (checked before solving anything).
pub fn check_work(states: usize, s: &LnmpcSettings) -> Result<()> {
    if states as u64 > MAX_OCP_STATES {
        crate::bail!(
            "states: {states} states, above the limit of {MAX_OCP_STATES}; split the input"
        );
    }
    let iters = match s.mode {
        SolverMode::Converged => s.max_iterations,
        _ => s.rti_iterations,
    };
    let work = states as f64 * s.horizon_steps as f64 * f64::from(iters);
    if work > MAX_OCP_WORK {
        crate::bail!(
            "{states} states × {} horizon steps × {iters} iterations = {work:.3e}, above the limit of {MAX_OCP_WORK:.0e}; use fewer states, a shorter horizon or fewer iterations",
            s.horizon_steps
        );
    }
    Ok(())
}

/// Parse `text` and solve: the JSON output document, `{"settings": {every key resolved},
/// "solutions": [...]}`.
pub fn run_json(text: &str) -> Result<serde_json::Value> {
    let input: OcpInput = serde_json::from_str(text)
        .map_err(|e| crate::invalid!("parsing the OCP input JSON: {e}"))?;
    run_input(&input)
}

/// [`run_json`] on an input document already parsed into a JSON value (the Python package's dict);
/// a malformed document is refused with serde's message (no line or column: there is no text).
pub fn run_value(doc: serde_json::Value) -> Result<serde_json::Value> {
    let input: OcpInput =
        serde_json::from_value(doc).map_err(|e| crate::invalid!("OCP input: {e}"))?;
    run_input(&input)
}

/// Solve a parsed input: the output document.
pub fn run_input(input: &OcpInput) -> Result<serde_json::Value> {
    let (settings, params) = input.settings.resolve()?;
    let sols = solve_all(input)?;
    Ok(serde_json::json!({
        "settings": OcpSettingsInput::resolved(&settings, &params),
        "solutions": sols,
    }))
}
