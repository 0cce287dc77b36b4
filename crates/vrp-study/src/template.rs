//! `vrpg show`: a scenario as a commented TOML template.
//!
//! The text is `toml::to_string` of the scenario with a comment above every key (meaning, unit, range,
//! the paper's value) and above every section, the optional keys that are not set written out as
//! commented-out examples, and the test hooks commented out while they are at their (inactive)
//! defaults. Comments and commented-out keys do not change what the file parses to, so the template
//! runs exactly like the scenario it was made from (`tests/show_and_help.rs` in `vrpg` checks it
//! byte for byte against the presets).
//!
//! The comments come from [`FIELDS`]. A test serialises every preset and every path and current type
//! and fails if a key has no entry or an entry names no key, so a field added to the scenario schema
//! without a line here fails the tests.

use crate::error::Result;
use vrp_guidance::scenario::Scenario;

/// What the template says about one key or section.
#[derive(Debug, Clone, Copy)]
pub struct Field {
    /// Dotted path (`guidance.lnmpc.horizon_steps`); a `*` segment matches any one name
    /// (`guidance.*.projector.window`). A section's own entry is its path.
    pub key: &'static str,
    /// Meaning, unit, range and default (or the paper's value).
    pub doc: &'static str,
    /// For an optional key (absent unless set): a value to show, commented out, when it is not set.
    pub example: Option<&'static str>,
    /// A test hook: written commented out while it has the value given here (its inactive default).
    pub hook_default: Option<&'static str>,
}

const fn f(key: &'static str, doc: &'static str) -> Field {
    Field {
        key,
        doc,
        example: None,
        hook_default: None,
    }
}

const fn optional(key: &'static str, doc: &'static str, example: &'static str) -> Field {
    Field {
        key,
        doc,
        example: Some(example),
        hook_default: None,
    }
}

const fn hook(key: &'static str, doc: &'static str, default: &'static str) -> Field {
    Field {
        key,
        doc,
        example: None,
        hook_default: Some(default),
    }
}

/// The template's comments, one per key and section of the scenario schema.
pub const FIELDS: &[Field] = &[
    f("name", "Run name: the output folder OUT/NAME/. A relative path of 1-200 characters whose parts do not start with '.'."),
    f("description", "Free text, copied into summary.json."),
    f("duration", "Simulated time (s), in (0, 1e7]. Paper Sect. 6.1: 370."),
    f("seed", "Seed of every random element (Gauss-Markov current); the same seed gives the same run."),
    // [vehicle]
    f("vehicle", "The vehicle: a preset (`vrpg presets` lists them) and the plant's perturbation."),
    f("vehicle.preset", "Vehicle preset (the paper's is \"blucy\"; provenance in docs/design/vehicles.md)."),
    f("vehicle.mass_perturbation", "Fractional change of every inertia term of the plant only (the controllers keep the preset), in [-0.9, 10]. 0.2 = +20 %."),
    f("vehicle.damping_perturbation", "Fractional change of every damping term of the plant only, in [-0.9, 10]."),
    f("vehicle.nominal_damping", "Damping of the controllers' model: \"linearised-at-reference\" (quadratic terms linearised at U_d) | \"linear\" (paper Eq. 4, linear terms only)."),
    f("vehicle.mass", "Rigid-body mass m (kg) > 0 (Fossen 2021 Eq. 6.7). Written out by `vrpg show`; set any to override the preset (docs/vehicles.md)."),
    f("vehicle.mass_xg", "m x_g (kg m): mass times the CG's surge offset from the body origin. Written out by `vrpg show`; set any to override the preset (docs/vehicles.md)."),
    f("vehicle.m11", "M_11 = m - X_udot (kg), inertia plus added mass in surge (Fossen 2021 Eq. 6.8). Written out by `vrpg show`; set any to override the preset (docs/vehicles.md)."),
    f("vehicle.m22", "M_22 = m - Y_vdot (kg), sway. Written out by `vrpg show`; set any to override the preset (docs/vehicles.md)."),
    f("vehicle.m33", "M_33 = I_z - N_rdot (kg m^2), yaw. Written out by `vrpg show`; set any to override the preset (docs/vehicles.md)."),
    f("vehicle.m23", "M_23 = M_32 = m x_g - Y_rdot (kg m), sway-yaw coupling. Written out by `vrpg show`; set any to override the preset (docs/vehicles.md)."),
    f("vehicle.d11", "Linear surge damping -X_u (kg/s). Written out by `vrpg show`; set any to override the preset (docs/vehicles.md)."),
    f("vehicle.d22", "Linear sway damping -Y_v (kg/s). Written out by `vrpg show`; set any to override the preset (docs/vehicles.md)."),
    f("vehicle.d23", "Linear sway-yaw damping -Y_r (kg m/s). Written out by `vrpg show`; set any to override the preset (docs/vehicles.md)."),
    f("vehicle.d32", "Linear yaw-sway damping -N_v (kg m/s). Written out by `vrpg show`; set any to override the preset (docs/vehicles.md)."),
    f("vehicle.d33", "Linear yaw damping -N_r (kg m^2/s). Written out by `vrpg show`; set any to override the preset (docs/vehicles.md)."),
    f("vehicle.x_uu", "Quadratic surge damping -X_|u|u (kg/m) >= 0. Written out by `vrpg show`; set any to override the preset (docs/vehicles.md)."),
    f("vehicle.y_vv", "Quadratic sway damping -Y_|v|v (kg/m) >= 0. Written out by `vrpg show`; set any to override the preset (docs/vehicles.md)."),
    f("vehicle.n_rr", "Quadratic yaw damping -N_|r|r (kg m^2) >= 0. Written out by `vrpg show`; set any to override the preset (docs/vehicles.md)."),
    f("vehicle.surge_force_max", "Largest forward surge force tau_X (N) > 0. Written out by `vrpg show`; set any to override the preset (docs/vehicles.md)."),
    f("vehicle.surge_force_reverse_max", "Largest reverse surge force |tau_X| (N) > 0. Written out by `vrpg show`; set any to override the preset (docs/vehicles.md)."),
    f("vehicle.yaw_torque_max", "Largest yaw moment |tau_N| (N m) > 0. Written out by `vrpg show`; set any to override the preset (docs/vehicles.md)."),
    // [initial]
    f("initial", "Initial pose (NED: x North, y East, heading from North) and velocity over ground. Paper Sect. 6.1: (20 m, 0), heading 0, at rest."),
    f("initial.x", "North position (m), |x| <= 1e6."),
    f("initial.y", "East position (m), |y| <= 1e6."),
    f("initial.psi_deg", "Heading (deg from North, clockwise), any finite value (wrapped)."),
    f("initial.u", "Surge speed over ground (m/s), in [-20, 20]."),
    f("initial.v", "Sway speed over ground (m/s), in [-20, 20]."),
    f("initial.r", "Yaw rate (rad/s), in [-20, 20]."),
    // [path]
    f("path", "The reference path: type = \"circle\" (paper Eqs. 76-77) | \"line\" | \"spline\" | \"polyline\" | \"lemniscate\"."),
    f("path.type", "Path type: \"circle\" | \"line\" | \"spline\" | \"polyline\" | \"lemniscate\"."),
    f("path.center", "Centre [x, y] (m, NED)."),
    f("path.radius", "Circle radius (m), in [1e-3, 1e6]. Paper: 30."),
    f("path.start", "A point [x, y] (m) on the line; zeta = 0 there."),
    f("path.course_deg", "Direction of the line (deg from North)."),
    f("path.waypoints", "Waypoints [[x, y], ...] (m, NED), at least 2 (or give waypoints_file): the natural cubic spline through them, or the straight legs of a polyline."),
    f("path.waypoints_file", "A waypoint file instead of waypoints: CSV of x, y (m, NED) or a GeoJSON LineString in WGS-84 longitude/latitude; relative to the scenario file."),
    f("path.datum", "Datum [latitude, longitude] (deg) of the local NED frame for a GeoJSON file. Default: its first point."),
    f("path.knots", "Spline knot spacing: \"centripetal\" (default) | \"chord-length\" | \"uniform\" (docs/vehicles.md)."),
    f("path.fillet_radius", "Polyline: radius of the circular fillets joining the legs (m) > 0. Default 10; a warning below the turning radius U_d/r_max."),
    f("path.acceptance_radius", "Polyline: circle of acceptance R_switch of the LOS laws' waypoint switching (m), below the shortest leg. Default 5."),
    f("path.a", "Lemniscate half-length (m), in [1e-3, 1e6]."),
    f("path.b", "Lemniscate width factor (m), in [1e-3, 1e6]."),
    f("path.zeta0", "Initial path parameter zeta(0): rad on the circle and the lemniscate, m along the line, knot index on the spline."),
    // [reference]
    f("reference", "The reference point's speed and the virtual reference point (VRP) offset."),
    f("reference.ud", "Path speed U_d (m/s), in (0, 10]. The paper does not state it; 0.5 (docs/design/modelling.md section 4)."),
    f("reference.ex", "VRP offset E_x ahead of the pivot point (m), in (0, 100]. Paper: 0.8."),
    // [current]
    f("current", "Sea current, Fossen's convention (the direction the water flows toward, deg from North): type = \"none\" | \"constant\" | \"sinusoidal\" (paper Eq. 78) | \"gauss-markov\" (optional speed_max = cap in m/s)."),
    f("current.type", "Current type: \"none\" | \"constant\" | \"sinusoidal\" | \"gauss-markov\"."),
    f("current.speed", "Speed (m/s), in [0, 10] (the mean speed for gauss-markov). Paper: 0.3."),
    f("current.direction_deg", "Direction the water flows toward (deg from North). Paper scenario (i): 30."),
    f("current.amplitude_deg", "Amplitude A of the direction's oscillation (deg), in [-360, 360]. Paper Eq. 78: 105."),
    f("current.omega", "Angular frequency of the oscillation (rad/s), in [0, 100]. Paper Eq. 78: 0.1."),
    f("current.bias_deg", "Mean direction theta_bias (deg). Paper Eq. 78: -75."),
    f("current.phase_deg", "Phase phi of the oscillation (deg), in [-360, 360]: theta = bias + amplitude sin(omega t + phi). Eq. 78 prints none: 0 (docs/ablation.md)."),
    f("current.mu_speed", "Gauss-Markov rate of the speed (1/s), in [0, 10]. Default 0.01."),
    f("current.mu_direction", "Gauss-Markov rate of the direction (1/s), in [0, 10]. Default 0.01."),
    f("current.sigma_speed", "Speed noise intensity (m/s/sqrt(s)), in [0, 10]. Default 0.005."),
    f("current.sigma_direction_deg", "Direction noise intensity (deg/sqrt(s)), in [0, 360]. Default 1."),
    f("current.speed_max", "Gauss-Markov speed cap (m/s), in [speed, 10]. Optional; default: twice the mean speed."),
    // [rates]
    f("rates", "Step sizes: the plant, the inner loop and the guidance law run at nested rates."),
    f("rates.plant_dt", "Plant integration step (s, RK4). Default 0.01."),
    f("rates.inner_dt", "Inner-loop period (s), a whole multiple of plant_dt. Default 0.01."),
    f("rates.guidance_dt", "Guidance period delta (s), a whole multiple of inner_dt. Paper Sect. 6.1: 0.1."),
    f("rates.record_every", "Record every this many guidance steps in timeseries.csv (>= 1)."),
    // [input_box]
    f("input_box", "The admissible guidance outputs (paper Eq. 39d): surge-speed and yaw-rate references."),
    f("input_box.u_min", "Lowest surge-speed reference (m/s), |u_min| <= 20, below u_max. Paper: 0."),
    f("input_box.u_max", "Highest surge-speed reference (m/s), |u_max| <= 20. Paper: 1."),
    f("input_box.r_min", "Lowest yaw-rate reference (rad/s), |r_min| <= 10, below r_max. Paper: -0.2."),
    f("input_box.r_max", "Highest yaw-rate reference (rad/s), |r_max| <= 10. Paper: 0.2."),
    // [guidance]
    f("guidance", "The guidance law and the settings of every law (only the chosen law's are used; all are checked)."),
    f("guidance.law", "Guidance law (`vrpg presets` describes each)."),
    f("guidance.lyapunov", "Auxiliary Lyapunov law (paper Eq. 43): also the LNMPC's CLF reference and fallback."),
    f("guidance.lyapunov.k1", "Gain k1 (1/s) > 0. Paper: 0.8."),
    f("guidance.lyapunov.k2", "Gain k2 (1/s) > 0. Paper: 1."),
    f("guidance.vrp_pi", "VRP-PI baseline (after Degorre et al. 2024a; reconstruction, docs/design/baselines.md)."),
    f("guidance.vrp_pi.p_xe", "Proportional gain P_xe on x_e (1/s) >= 0. Paper: 1."),
    f("guidance.vrp_pi.p_ye", "Proportional gain P_ye on y_e (1/s) >= 0. Paper: 1."),
    f("guidance.vrp_pi.i_xe", "Integral gain I_xe on x_e (1/s^2) >= 0. Paper: 0.01."),
    f("guidance.vrp_pi.i_ye", "Integral gain I_ye on y_e (1/s^2) >= 0. Paper: 0.01."),
    f("guidance.ao_los", "AO-LOS baseline (after Martinovic et al. 2024; reconstruction, docs/design/baselines.md)."),
    f("guidance.ao_los.delta", "Look-ahead distance Delta (m) > 0. Paper: 3."),
    f("guidance.ao_los.aim", "The point steered onto the path: \"pivot\" (the pivot point, default) | \"vrp\" (the virtual reference point whose errors are recorded; docs/ablation.md)."),
    f("guidance.ao_los.observer", "AO-LOS's adaptive sideslip observer (the structure of paper Eq. 25 on the LOS kinematics)."),
    f("guidance.ao_los.observer.rho_x", "rho_x (1/s) > 0. Default 5 (the paper's rho_eps)."),
    f("guidance.ao_los.observer.rho_theta", "rho_theta (1/s) > 0. Default 0.05 (the paper's rho_beta)."),
    f("guidance.ao_los.observer.sigma", "Sigma > 0. Default 1.2 (the paper's Sigma = 1.2 I)."),
    f("guidance.ao_los.observer.s_x0", "S_x(0) > 0. Default 0.24 = Sigma/rho_x."),
    f("guidance.ao_los.observer.s_theta0", "S_theta(0) > 0. Default 0.24 (not given in the paper)."),
    f("guidance.ao_los.observer.substeps", "RK4 sub-steps per guidance step, >= 1. Default 2."),
    f("guidance.ao_los.observer.small_angle", "true: read theta-hat as beta-hat (paper Assumption 5); false: beta-hat = atan(theta-hat)."),
    f("guidance.plos", "Fossen's proportional LOS course law (MSS LOSchi.m)."),
    f("guidance.plos.delta", "Look-ahead distance Delta (m) > 0, typically 5-20. Default 10."),
    f("guidance.plos.course_from_velocity", "true: turn the course command into a heading with the measured crab angle."),
    f("guidance.ilos", "Fossen's integral LOS heading law (Borhaug et al. 2008, MSS ILOSpsi.m)."),
    f("guidance.ilos.delta", "Look-ahead distance Delta (m) > 0. Default 10."),
    f("guidance.ilos.kappa", "Integral gain kappa >= 0 (K_i = kappa/Delta). Default 0.1."),
    f("guidance.alos", "Fossen's adaptive LOS heading law (Fossen & Aguiar 2024, MSS ALOSpsi.m)."),
    f("guidance.alos.delta", "Look-ahead distance Delta (m) > 0. Default 10."),
    f("guidance.alos.gamma", "Adaptation gain gamma > 0. Default 0.001."),
    f("guidance.alos.beta_max_deg", "Projection bound of the crab-angle estimate (deg). Default 60 (the paper's scenarios reach 40-50 deg)."),
    f("guidance.*.speed", "Along-track speed law u_ref = sat(U_d + K_xe x_e)."),
    f("guidance.*.speed.k_xe", "Along-track gain K_xe (1/s) >= 0. Default 2.5 (the paper's AO-LOS value)."),
    f("guidance.*.heading", "Heading-to-yaw-rate law r_ref = sat(filtered d(psi_d)/dt + k_psi ssa(psi_d - psi))."),
    f("guidance.*.heading.k_psi", "Heading gain k_psi (1/s) > 0. Default 2 (docs/design/baselines.md)."),
    f("guidance.*.heading.t_f", "Time constant T_f (s) > 0 of the filtered derivative of psi_d. Default 1."),
    f("guidance.*.heading.feedforward", "true: add the filtered derivative of psi_d."),
    f("guidance.*.projector", "Closest-point search on the path, in a window around the previous closest point."),
    f("guidance.*.projector.window", "Half-width of the search window (m of arc length) > 0. Default 10."),
    f("guidance.*.projector.samples", "Coarse samples across the window, >= 3 (odd keeps the previous point). Default 21."),
    f("guidance.lnmpc", "Lyapunov-constrained NMPC (paper Eq. 39), solved by PANOC; docs/solver.md."),
    f("guidance.lnmpc.formulation", "\"smooth\" (default: Eq. 39 plus an input-rate penalty, a stiffer state weight, a better-conditioned hard CLF (39e), a rate limit on the first input and the sideslip predicted as a drift, so the commands are ones a thruster can follow) | \"paper\" (Eq. 39 exactly; the six fields below are then ignored). docs/solver.md."),
    f("guidance.lnmpc.increment_weight", "Smooth formulation: weights [w_u, w_r] of the input-rate penalty sum_k ||v_k - v_(k-1)||^2_W / delta (v_(-1) = the applied input), each >= 0."),
    f("guidance.lnmpc.added_q_diag", "Smooth formulation: added to q_diag (weights of x_e, y_e, psi_e), each >= 0; gives back the bandwidth the rate penalty takes."),
    f("guidance.lnmpc.clf_reference_margin", "Smooth formulation: the CLF constraint (39e) compares against Eq. (43) clipped into the input box inset by these fractions [m_u, m_r] of each input's range, each in [0, 0.45]."),
    f("guidance.lnmpc.clf_slack", "Smooth formulation: slack of the stage-0 CLF constraint, dV1/dt(v0) <= dV1/dt(h) + slack (m^2/s), in [0, 1]."),
    optional("guidance.lnmpc.input_rate_limit", "Smooth formulation: rate limit [du/dt (m/s^2), dr/dt (rad/s^2)] of the commands, each > 0 (the first input stays within dt times this of the applied one). Not set: the vehicle's surge_force_max/m11, yaw_torque_max/m33.", "[0.41, 0.8]"),
    f("guidance.lnmpc.sideslip_prediction", "Smooth formulation: \"drift\" (default: the measured ground sway v held fixed in NED over the horizon, as a current is; needs a ground-velocity measurement, the observer's beta_hat is not used) | \"angle\" (the paper's beta_hat held relative to the heading, Eqs. 21, 36). docs/solver.md, \"Sideslip as a drift\"."),
    f("guidance.lnmpc.cost_form", "Cost: \"paper\" (||v||^2_R, Eq. 39a; plans the speed down at the horizon's end, docs/ocp-json.md) | \"deviation\" (||v - [U_d, d(psi_d)/dt]||^2_R)."),
    f("guidance.lnmpc.clf", "CLF constraint (39e): \"first\" (stage 0, hard) | \"all\" (hard at 0, softened later; experimental) | \"off\"."),
    f("guidance.lnmpc.horizon_steps", "Horizon N (stages), in [1, 1000]. Paper: 50 (T_p = 5 s)."),
    f("guidance.lnmpc.dt", "Prediction step delta (s), in (0, 10]; matches rates.guidance_dt for the warm start. Paper: 0.1."),
    f("guidance.lnmpc.q_diag", "Diagonal of Q, the weights of x_e, y_e, psi_e, each >= 0. Paper: [5, 5, 8]."),
    f("guidance.lnmpc.r_diag", "Diagonal of R, the weights of u, r, each > 0. Paper: [1.2, 1.2]."),
    optional("guidance.lnmpc.terminal_diag", "Diagonal of the terminal weight P, each >= 0. Not set: no terminal cost (the paper names P but never gives it).", "[1.0, 1.0, 1.0]"),
    f("guidance.lnmpc.clf_soft_weight", "Penalty weight rho of the softened CLF at stages k >= 1 (clf = \"all\" only), > 0."),
    f("guidance.lnmpc.mode", "\"converged\" (iterate to the tolerance) | \"rti\" (rti_iterations per step)."),
    f("guidance.lnmpc.tolerance", "Stop when the fixed-point residual is below this, in (0, 1]."),
    f("guidance.lnmpc.max_iterations", "Iteration limit per solve (converged mode), in [1, 100000]; the deterministic budget."),
    f("guidance.lnmpc.rti_iterations", "Iterations per step in rti mode, in [1, 1000]."),
    optional("guidance.lnmpc.time_budget_us", "Wall-time budget per solve (us) > 0; past it the law falls back to Eq. 43. Not set: no budget, so a seed fixes the run. On a vehicle: e.g. 20000 (20 % of 0.1 s).", "20000.0"),
    f("guidance.lnmpc.warm_start", "true: start from the previous solution shifted by one stage."),
    f("guidance.lnmpc.lbfgs_memory", "L-BFGS memory, in [1, 100]."),
    f("guidance.lnmpc.lbfgs_warm", "Experimental: keep the quasi-Newton pairs across steps (measured slower; default false)."),
    hook("guidance.lnmpc.fault", "TEST HOOK (fault injection for reliability tests; not for normal use): \"none\" | \"numerical-failure\" | \"time-out\" | \"nan-output\".", "\"none\""),
    hook("guidance.lnmpc.fault_every", "TEST HOOK: period of the injected fault (solves), >= 1.", "1"),
    // [inner_loop]
    f("inner_loop", "The inner loop that turns (u_ref, r_ref) into surge force and yaw torque."),
    f("inner_loop.kind", "Inner loop (`vrpg presets` describes each)."),
    f("inner_loop.pi", "Model-based PI speed and yaw-rate loop."),
    f("inner_loop.pi.kp_u", "Surge proportional gain (1/s) > 0."),
    f("inner_loop.pi.ki_u", "Surge integral gain (1/s^2) >= 0."),
    f("inner_loop.pi.kp_r", "Yaw-rate proportional gain (1/s) > 0."),
    f("inner_loop.pi.ki_r", "Yaw-rate integral gain (1/s^2) >= 0."),
    f("inner_loop.nasmc", "Neural adaptive sliding-mode loop (paper Eqs. 63-72) with a boundary layer and sigma-modification."),
    f("inner_loop.nasmc.lambda_u", "lambda_ue (1/s) > 0. Paper: 0.1."),
    f("inner_loop.nasmc.lambda_r", "lambda_re (1/s) > 0. Paper: 0.2."),
    f("inner_loop.nasmc.k_u", "k_ue (1/s) > 0. Default 2."),
    f("inner_loop.nasmc.k_r", "k_re (1/s) > 0. Default 3."),
    f("inner_loop.nasmc.gamma_w_u", "Weight adaptation gain Gamma_u >= 0. Paper: 10."),
    f("inner_loop.nasmc.gamma_w_r", "Weight adaptation gain Gamma_r >= 0. Paper: 10."),
    f("inner_loop.nasmc.gamma_d_u", "Disturbance-bound adaptation gain gamma_Du >= 0. Paper: 3."),
    f("inner_loop.nasmc.gamma_d_r", "Disturbance-bound adaptation gain gamma_Dr >= 0. Paper: 5."),
    f("inner_loop.nasmc.switching", "Switching function: \"sat\" (boundary layer) | \"tanh\" | \"sign\" (as printed; chatters)."),
    f("inner_loop.nasmc.phi_u", "Boundary-layer width phi_u (m/s) > 0."),
    f("inner_loop.nasmc.phi_r", "Boundary-layer width phi_r (rad/s) > 0."),
    f("inner_loop.nasmc.sigma_w", "sigma-modification of the weights, >= 0."),
    f("inner_loop.nasmc.sigma_d", "sigma-modification of the disturbance bound, >= 0."),
    f("inner_loop.nasmc.w_max", "Projection bound on each weight (m/s^2 or rad/s^2) > 0."),
    f("inner_loop.nasmc.d_max", "Projection bound on the disturbance bound > 0."),
    f("inner_loop.nasmc.t_filter", "Time constant T_f (s) > 0 of the reference-derivative filter."),
    f("inner_loop.nasmc.width_u", "RBF width for u (m/s) > 0."),
    f("inner_loop.nasmc.width_v", "RBF width for v (m/s) > 0."),
    f("inner_loop.nasmc.width_r", "RBF width for r (rad/s) > 0."),
    // [observer]
    f("observer", "The sideslip (crab-angle) observer that feeds beta-hat to the guidance law."),
    f("observer.kind", "Sideslip observer (`vrpg presets` describes each)."),
    f("observer.aekf", "Adaptive Kalman-like sideslip observer (paper Eq. 25) on the VRP kinematics."),
    f("observer.aekf.parametrisation", "\"tan-beta\" (exact kinematics, theta = tan beta) | \"paper\" (the paper's small-angle form, Eqs. 20/22, signs corrected)."),
    f("observer.aekf.rho_eps", "rho_eps (1/s) > 0. Paper Sect. 6.1: 5."),
    f("observer.aekf.rho_beta", "rho_beta (1/s) > 0. Paper Sect. 6.1: 0.05."),
    f("observer.aekf.sigma", "Diagonal of Sigma, each > 0. Paper: [1.2, 1.2]."),
    optional("observer.aekf.s_eps0", "Diagonal of S_eps(0), each > 0. Not set: Sigma/rho_eps.", "[0.24, 0.24]"),
    f("observer.aekf.s_beta0", "S_beta(0) > 0."),
    f("observer.aekf.lambda0", "Lambda(0)."),
    f("observer.aekf.beta0_deg", "Initial beta-hat (deg)."),
    f("observer.aekf.substeps", "RK4 sub-steps per guidance step, in [1, 1000]."),
    // [mission]
    f("mission", "The end of an open path (spline, polyline): the reference point brakes and stops at the last waypoint."),
    f("mission.end", "When the run ends: \"duration\" (default) | \"at-path-end\" (when the mission is complete; open paths only)."),
    f("mission.deceleration", "Deceleration of the reference point before the end of the path (m/s^2), in [1e-4, 10]. Default 0.05."),
    f("mission.arrival_radius", "Distance of the vehicle from the final point within which the mission is complete (m), in [1e-3, 1e4]. Default 2."),
    // [sensors]
    f("sensors", "Sensor models between the plant and the guidance system (docs/sensors.md); default ideal."),
    f("sensors.enabled", "false (default): ideal sensors, the true pose and velocity at every guidance instant. true: the four channels below."),
    f("sensors.navigation", "The pose handed on: \"hold\" (default: the newest fix and compass reading, as in the paper's loop) | \"kalman\" (navigation filters: dead reckoning on the DVL between fixes, each fix blended in at the time it was taken; the gyro integrated, the compass blended in; docs/sensors.md)."),
    f("sensors.position", "Position fixes x, y (GNSS / USBL class)."),
    f("sensors.position.period", "Sample period (s), a whole multiple of rates.plant_dt, <= 100. Default 1."),
    f("sensors.position.sigma", "Noise standard deviation per axis (m), in [0, 100]. Default 0.7."),
    f("sensors.position.latency", "Latency (s), a whole multiple of rates.plant_dt, in [0, 100]. Default 0.1."),
    f("sensors.position.dropout", "Probability that a fix is lost, in [0, 1]. Default 0.02."),
    f("sensors.heading", "Heading psi (gyrocompass class)."),
    f("sensors.heading.period", "Sample period (s). Default 0.1."),
    f("sensors.heading.sigma_deg", "Noise standard deviation (deg), in [0, 180]. Default 0.2."),
    f("sensors.heading.latency", "Latency (s), a whole multiple of rates.plant_dt, in [0, 100]. Default 0.01."),
    f("sensors.heading.dropout", "Probability that a sample is lost, in [0, 1]. Default 0."),
    f("sensors.velocity", "Ground velocity u, v in body axes (DVL bottom-track class)."),
    f("sensors.velocity.period", "Sample period (s). Default 0.1."),
    f("sensors.velocity.sigma", "Noise standard deviation per axis (m/s), in [0, 10]. Default 0.01."),
    f("sensors.velocity.latency", "Latency (s), a whole multiple of rates.plant_dt, in [0, 100]. Default 0.05."),
    f("sensors.velocity.dropout", "Probability that a sample is lost, in [0, 1]. Default 0.02."),
    f("sensors.yaw_rate", "Yaw rate r (rate gyro class)."),
    f("sensors.yaw_rate.period", "Sample period (s). Default 0.1."),
    f("sensors.yaw_rate.sigma_deg", "Noise standard deviation (deg/s), in [0, 57.29]. Default 0.01."),
    f("sensors.yaw_rate.bias_deg", "Constant bias (deg/s), in [-57.29, 57.29]. Default 0.001."),
    f("sensors.yaw_rate.latency", "Latency (s), a whole multiple of rates.plant_dt, in [0, 100]. Default 0.01."),
    f("sensors.yaw_rate.dropout", "Probability that a sample is lost, in [0, 1]. Default 0."),
];

/// The allowed names of the keys that pick a component, read from the registries (so the template
/// cannot list a name that `run` would refuse, or miss one).
fn allowed(path: &str) -> Option<Vec<&'static str>> {
    use vrp_guidance::scenario::{
        names, GUIDANCE_REGISTRY, INNER_LOOP_REGISTRY, OBSERVER_REGISTRY,
    };
    match path {
        "vehicle.preset" => Some(vrp_guidance::model::VehicleParams::PRESETS.to_vec()),
        "guidance.law" => Some(names(GUIDANCE_REGISTRY)),
        "inner_loop.kind" => Some(names(INNER_LOOP_REGISTRY)),
        "observer.kind" => Some(names(OBSERVER_REGISTRY)),
        _ => None,
    }
}

/// Whether a `*`-pattern key matches a dotted path.
fn matches(pattern: &str, path: &str) -> bool {
    let (mut p, mut k) = (pattern.split('.'), path.split('.'));
    loop {
        match (p.next(), k.next()) {
            (None, None) => return true,
            (Some(a), Some(b)) if a == "*" || a == b => {}
            _ => return false,
        }
    }
}

/// The entry for a dotted path (exact entries before `*` patterns).
pub fn field(path: &str) -> Option<&'static Field> {
    FIELDS
        .iter()
        .find(|f| f.key == path)
        .or_else(|| FIELDS.iter().find(|f| matches(f.key, path)))
}

fn comment(out: &mut String, doc: &str) {
    // Wrapped at 100 columns so the file reads in a terminal.
    let mut line = String::from("#");
    for word in doc.split_whitespace() {
        if line.len() + 1 + word.len() > 100 && line.len() > 1 {
            out.push_str(&line);
            out.push('\n');
            line = String::from("#");
        }
        line.push(' ');
        line.push_str(word);
    }
    out.push_str(&line);
    out.push('\n');
}

/// The scenario as a commented TOML template (see the module docs). Parsing the result gives back
/// `scenario` exactly.
pub fn commented(scenario: &Scenario) -> Result<String> {
    let body = toml::to_string(scenario).map_err(|e| crate::invalid!("{e}"))?;
    let mut out = String::new();
    for line in [
        "vrp-guidance scenario. Units are SI (m, s, rad, N) unless a name ends in _deg (degrees); positions",
        "and directions are NED (x North, y East, angles from North, clockwise). Every key may be left out",
        "(its default is used) and unknown keys are errors. Lines starting with '#' are comments; a",
        "commented-out key shows an optional setting. `vrpg check-config FILE` checks a file, `vrpg run",
        "FILE` runs it; docs/design/modelling.md explains the modelling choices.",
    ] {
        out.push_str("# ");
        out.push_str(line);
        out.push('\n');
    }
    out.push('\n');

    let mut section = String::new();
    let mut seen: Vec<String> = Vec::new();
    // The optional keys of `section` that were not in the serialised text, as commented-out examples.
    let flush = |out: &mut String, section: &str, seen: &[String]| {
        for f in FIELDS {
            let Some(example) = f.example else { continue };
            let Some((parent, key)) = f.key.rsplit_once('.') else {
                continue;
            };
            if matches(parent, section) && !seen.iter().any(|s| s == key) {
                comment(out, f.doc);
                out.push_str(&format!("# {key} = {example}\n"));
            }
        }
    };
    for line in body.lines() {
        if let Some(header) = line.strip_prefix('[').and_then(|l| l.strip_suffix(']')) {
            flush(&mut out, &section, &seen);
            if !out.ends_with("\n\n") {
                out.push('\n');
            }
            section = header.to_string();
            seen.clear();
            if let Some(f) = field(&section) {
                comment(&mut out, f.doc);
            }
            out.push_str(line);
            out.push('\n');
            continue;
        }
        let Some((key, value)) = line.split_once(" = ") else {
            if !line.trim().is_empty() {
                out.push_str(line);
                out.push('\n');
            }
            continue;
        };
        let path = if section.is_empty() {
            key.to_string()
        } else {
            format!("{section}.{key}")
        };
        seen.push(key.to_string());
        match field(&path) {
            Some(f) => {
                match allowed(&path) {
                    Some(names) => {
                        let quoted: Vec<String> =
                            names.iter().map(|n| format!("\"{n}\"")).collect();
                        comment(
                            &mut out,
                            &format!("{} One of {}.", f.doc, quoted.join(" | ")),
                        );
                    }
                    None => comment(&mut out, f.doc),
                }
                if f.hook_default == Some(value) {
                    out.push_str("# ");
                }
            }
            None => comment(&mut out, "(no description)"),
        }
        out.push_str(line);
        out.push('\n');
    }
    flush(&mut out, &section, &seen);
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use vrp_guidance::scenario::{CurrentConfig, PathConfig, PRESETS};

    /// Scenarios that together contain every key of the schema: the presets, every path and current
    /// type, and every optional key set.
    fn samples() -> Vec<Scenario> {
        let mut v: Vec<Scenario> = PRESETS
            .iter()
            .map(|(n, _)| Scenario::preset(n).unwrap())
            .collect();
        // As `vrpg show` prints it: the vehicle's coefficients written out.
        v.push(Scenario::default().resolved().unwrap());
        let base = Scenario::default();
        for path in [
            PathConfig::Line {
                start: [0.0, 0.0],
                course_deg: 0.0,
                zeta0: 0.0,
            },
            PathConfig::Spline {
                waypoints: vec![[0.0, 0.0], [10.0, 0.0]],
                waypoints_file: Some("route.csv".into()),
                datum: Some([0.0, 0.0]),
                knots: Default::default(),
                zeta0: 0.0,
            },
            PathConfig::Polyline {
                waypoints: vec![[0.0, 0.0], [10.0, 0.0], [10.0, 10.0]],
                waypoints_file: Some("route.geojson".into()),
                datum: Some([0.0, 0.0]),
                fillet_radius: 2.0,
                acceptance_radius: 1.0,
                zeta0: 0.0,
            },
            PathConfig::Lemniscate {
                center: [0.0, 0.0],
                a: 10.0,
                b: 5.0,
                zeta0: 0.0,
            },
        ] {
            v.push(Scenario {
                path,
                ..base.clone()
            });
        }
        for current in [
            CurrentConfig::Constant {
                speed: 0.1,
                direction_deg: 0.0,
            },
            CurrentConfig::GaussMarkov {
                speed: 0.2,
                direction_deg: 10.0,
                mu_speed: 0.01,
                mu_direction: 0.01,
                sigma_speed: 0.005,
                sigma_direction_deg: 1.0,
                speed_max: Some(0.4),
            },
        ] {
            v.push(Scenario {
                current,
                ..base.clone()
            });
        }
        let mut opt = base;
        opt.guidance.lnmpc.terminal_diag = Some([1.0, 2.0, 3.0]);
        opt.guidance.lnmpc.time_budget_us = Some(1e4);
        opt.guidance.lnmpc.input_rate_limit = Some([0.41, 0.8]);
        opt.observer.aekf.s_eps0 = Some([0.3, 0.3]);
        v.push(opt);
        v
    }

    /// Every dotted key (and section) of a scenario's TOML.
    fn keys(s: &Scenario) -> Vec<String> {
        fn walk(prefix: &str, t: &toml::Table, out: &mut Vec<String>) {
            for (k, v) in t {
                let p = if prefix.is_empty() {
                    k.clone()
                } else {
                    format!("{prefix}.{k}")
                };
                out.push(p.clone());
                if let toml::Value::Table(sub) = v {
                    walk(&p, sub, out);
                }
            }
        }
        let t: toml::Table = toml::from_str(&toml::to_string(s).unwrap()).unwrap();
        let mut out = Vec::new();
        walk("", &t, &mut out);
        out
    }

    #[test]
    fn every_key_has_an_entry_and_every_entry_a_key() {
        let all: Vec<String> = samples().iter().flat_map(keys).collect();
        let mut missing: Vec<&String> = all.iter().filter(|k| field(k).is_none()).collect();
        missing.sort();
        missing.dedup();
        assert!(
            missing.is_empty(),
            "scenario keys without an entry in template::FIELDS: {missing:?}"
        );
        for f in FIELDS {
            assert!(
                all.iter().any(|k| matches(f.key, k)),
                "template::FIELDS entry `{}` matches no scenario key",
                f.key
            );
        }
    }

    #[test]
    fn template_parses_back_to_the_scenario_and_shows_the_optional_keys() {
        for s in samples() {
            let text = commented(&s).unwrap();
            let back: Scenario = toml::from_str(&text).unwrap();
            assert_eq!(back, s, "{text}");
            assert!(!text.contains("(no description)"), "{text}");
        }
        let text = commented(&Scenario::preset("paper-constant-current").unwrap()).unwrap();
        let law =
            "# Guidance law (`vrpg presets` describes each). One of \"lyapunov\" | \"vrp-pi\" |";
        assert!(text.contains(law), "{text}");
        for line in [
            "# time_budget_us = 20000.0",
            "# terminal_diag = [1.0, 1.0, 1.0]",
            "# fault = \"none\"",
            "# fault_every = 1",
        ] {
            assert!(text.lines().any(|l| l == line), "missing `{line}`:\n{text}");
        }
        // A test hook that is set is written as an active key.
        let mut s = Scenario::default();
        s.guidance.lnmpc.fault_every = 3;
        let text = commented(&s).unwrap();
        assert!(text.lines().any(|l| l == "fault_every = 3"), "{text}");
    }

    #[test]
    fn star_patterns_match_one_segment() {
        assert!(matches("guidance.*.speed.k_xe", "guidance.plos.speed.k_xe"));
        assert!(!matches("guidance.*.speed.k_xe", "guidance.plos.speed"));
        assert!(!matches("guidance.*", "guidance.a.b"));
    }
}
