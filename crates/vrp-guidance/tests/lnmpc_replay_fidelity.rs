//! The benchmarks and `examples/lnmpc_replay.rs` time the LNMPC on problems recorded from a closed
//! loop. That is only a measurement of the closed loop if the recorded problems are the ones the law
//! solved: rebuilt from the recorded samples with `LnmpcProblemData` (the law's `ocp_data`) and
//! `Scenario::lnmpc_settings`, and solved in order by a fresh solver (warm-started, the previous
//! command as `v₋₁`), they must give back every applied command exactly — the same arithmetic in the
//! same order. Before `lnmpc_settings` the recording used the scenario section as written, without
//! the command rate limit the scenario fills in, and the replay differed by up to 0.21 m/s.

use vrp_guidance::guidance::LnmpcProblemData;
use vrp_guidance::scenario::Scenario;
use vrp_guidance::sim::Sample;
use vrp_guidance::solver::{InitialGuess, LnmpcSolver, SideslipPrediction};

fn replay_mismatch(preset: &str, side: SideslipPrediction, seconds: f64) -> (f64, usize) {
    let mut scn = Scenario::preset(preset).unwrap();
    scn.guidance.lnmpc.sideslip_prediction = side;
    let settings = scn.lnmpc_settings().unwrap();
    let (path, _) = scn.path.build().unwrap();
    let mut sim = scn.build().unwrap();
    let mut problems = Vec::new();
    let mut rec = |s: &Sample| {
        let ctx = s.guidance_context(path.as_ref(), scn.reference, scn.input_box, settings.dt);
        let p = LnmpcProblemData::new(&settings, scn.guidance.lyapunov, &ctx);
        problems.push((p, [s.command.u_ref, s.command.r_ref]));
    };
    sim.run_for(seconds, &mut rec).unwrap();
    let mut solver = LnmpcSolver::new(settings).unwrap();
    let mut prev: Option<[f64; 2]> = None;
    let mut worst = 0.0f64;
    for (p, applied) in &problems {
        let out = solver
            .solve(&p.problem(prev.as_slice()), InitialGuess::Shifted)
            .unwrap();
        let d = (out.first_input[0] - applied[0])
            .abs()
            .max((out.first_input[1] - applied[1]).abs());
        worst = worst.max(d);
        prev = Some(*applied);
    }
    (worst, problems.len())
}

#[test]
fn recorded_problems_are_the_ones_the_law_solved() {
    for side in [SideslipPrediction::Drift, SideslipPrediction::Angle] {
        for preset in ["paper-constant-current", "paper-varying-current"] {
            let (worst, steps) = replay_mismatch(preset, side, 60.0);
            assert!(steps >= 600, "{steps}");
            assert_eq!(
                worst, 0.0,
                "{preset}, {side:?}: replay differs by {worst:e}"
            );
        }
    }
}
