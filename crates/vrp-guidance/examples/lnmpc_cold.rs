//! What the cold start's rule (`InitialGuess::Cold`: the auxiliary-law start, and the steady and zero
//! starts only where its solution stops) keeps of the three starts and what it saves: the
//! measurements behind `docs/solver.md`, "Far from the path".
//!
//! ```sh
//! cargo run --release -p vrp-guidance --example lnmpc_cold                 # 20000 states, seed 1
//! cargo run --release -p vrp-guidance --example lnmpc_cold -- 20000 2 pi   # ψ_e in [−π, π], seed 2
//! ```
//!
//! Two sets of states, Eq. (39) with both cost forms (clf = first, ψ̇_d = U_d/30, default settings):
//! 1. fresh seeded states far from the path (x_e, y_e uniform in [−10, 10] m, ψ_e in [−π/2, π/2], or
//!    [−π, π] with `pi`), generated here (`math::Rng`), not the IPOPT fixtures' states: on each the rule
//!    is compared with all three starts solved (the lowest cost kept, the earlier `Cold`). A *miss* is
//!    a state where the three starts find a cost lower by more than 1e-6 (relative) than the rule's.
//! 2. the 40 states `scripts/bench/ocp_compare.py` times `vrpg ocp` on (evenly spaced over the closed
//!    loop of `paper-constant-current` with `formulation = "paper"`), and all 3700 of that loop.
//!
//! Work is counted in passes (`SolveWork`: gradient + cost passes + Riccati recursions,
//! deterministic); the times are medians of one run on a shared machine — compare them only with
//! each other.

use std::error::Error;
use vrp_guidance::math::Rng;
use vrp_guidance::scenario::Scenario;
use vrp_guidance::sim::Sample;
use vrp_guidance::solver::{
    CostForm, Formulation, InitialGuess, LnmpcSettings, LnmpcSolver, OcpParams, OcpProblem,
    SolveOutcome,
};

fn passes(o: &SolveOutcome) -> u32 {
    o.work.gradient_passes + o.work.cost_passes + o.work.gn_directions
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// The rule against the three starts on `states`; prints one line per cost form.
fn compare(label: &str, states: &[[f64; 3]]) -> Result<(), Box<dyn Error>> {
    let psid = vec![0.5 / 30.0; 50];
    for form in [CostForm::Paper, CostForm::Deviation] {
        let mut solver = LnmpcSolver::new(LnmpcSettings {
            cost_form: form,
            ..LnmpcSettings::paper()
        })?;
        let (mut more, mut miss, mut aux_worse) = (0usize, 0usize, 0usize);
        let (mut w_rule, mut w_three) = (0u64, 0u64);
        let (mut t_rule, mut t_three) = (Vec::new(), Vec::new());
        for &chi0 in states {
            let prob = OcpProblem {
                chi0,
                psid_dot: &psid,
                params: OcpParams::default(),
                prev_inputs: &[],
            };
            let rule = solver.solve(&prob, InitialGuess::Cold)?;
            let (mut best, mut w, mut t) = (f64::INFINITY, 0u32, 0.0);
            let mut aux = None;
            for g in [
                InitialGuess::Auxiliary,
                InitialGuess::Steady,
                InitialGuess::Zero,
            ] {
                let o = solver.solve(&prob, g)?;
                aux.get_or_insert(o);
                best = best.min(o.cost);
                w += passes(&o);
                t += o.solve_time_us;
            }
            let aux = aux.expect("three starts");
            more += (rule.work.gradient_passes > aux.work.gradient_passes) as usize;
            miss += (best < rule.cost * (1.0 - 1e-6)) as usize;
            aux_worse += (aux.cost > best * (1.0 + 1e-6)) as usize;
            w_rule += u64::from(passes(&rule));
            w_three += u64::from(w);
            t_rule.push(rule.solve_time_us);
            t_three.push(t);
        }
        let n = states.len();
        println!(
            "{label} {form:?}: {n} states; more starts tried on {more}; the auxiliary start alone worse than \
             the three on {aux_worse}, the rule on {miss}; passes per state {:.1} (three starts {:.1}); \
             median µs {:.1} (three starts {:.1})",
            w_rule as f64 / n as f64,
            w_three as f64 / n as f64,
            median(&mut t_rule),
            median(&mut t_three),
        );
    }
    Ok(())
}

fn main() -> Result<(), Box<dyn Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let n: usize = args.first().map_or(Ok(20_000), |a| a.parse())?;
    let seed: u64 = args.get(1).map_or(Ok(1), |a| a.parse())?;
    let psi_max = match args.get(2).map(String::as_str) {
        Some("pi") => std::f64::consts::PI,
        None => std::f64::consts::FRAC_PI_2,
        Some(x) => return Err(format!("third argument '{x}': pi or nothing").into()),
    };
    let mut rng = Rng::new(seed);
    let far: Vec<[f64; 3]> = (0..n)
        .map(|_| {
            [
                rng.uniform_in(-10.0, 10.0),
                rng.uniform_in(-10.0, 10.0),
                rng.uniform_in(-psi_max, psi_max),
            ]
        })
        .collect();
    compare(&format!("far (seed {seed}, |ψ_e| ≤ {psi_max:.3})"), &far)?;

    let mut scn = Scenario::preset("paper-constant-current")?;
    scn.guidance.lnmpc.formulation = Formulation::Paper;
    let mut sim = scn.build()?;
    let mut lp = Vec::new();
    sim.run_for(scn.duration, &mut |s: &Sample| {
        lp.push([s.errors.x_e, s.errors.y_e, s.errors.psi_e])
    })?;
    // numpy's linspace(0, len − 1, 40).astype(int) of ocp_compare.py.
    let bench: Vec<[f64; 3]> = (0..40)
        .map(|i| lp[((lp.len() - 1) as f64 * i as f64 / 39.0) as usize])
        .collect();
    compare("ocp_compare.py's 40", &bench)?;
    compare("closed loop (all)", &lp)?;
    Ok(())
}
