//! The LNMPC in the paper's closed loop (preset: LNMPC + AEKF + NASMC): injected solver faults are
//! applied as the auxiliary-law fallback and counted in the run summary; a clean run has no fallback.

use vrp_guidance::scenario::Scenario;
use vrp_guidance::sim::NullRecorder;
use vrp_guidance::solver::FaultInjection;

fn run(fault: FaultInjection, every: u32, seconds: f64) -> vrp_guidance::sim::RunSummary {
    let mut scn = Scenario::preset("paper-constant-current").unwrap();
    assert_eq!(scn.guidance.law, "lnmpc");
    scn.guidance.lnmpc.fault = fault;
    scn.guidance.lnmpc.fault_every = every;
    // A loaded CI machine must not turn into time-outs here: the budget is tested by injection.
    scn.guidance.lnmpc.time_budget_us = None;
    let mut sim = scn.build().unwrap();
    sim.run_for(seconds, &mut NullRecorder).unwrap()
}

#[test]
fn injected_faults_are_counted_as_fallbacks_and_a_clean_run_has_none() {
    let clean = run(FaultInjection::None, 1, 10.0);
    assert_eq!(clean.guidance_steps, 100);
    assert_eq!(clean.fallbacks, 0);
    for fault in [
        FaultInjection::TimeOut,
        FaultInjection::NumericalFailure,
        FaultInjection::NanOutput,
    ] {
        let s = run(fault, 10, 10.0);
        assert_eq!(s.fallbacks, 10, "{fault:?}: every 10th of 100 solves");
    }
}
