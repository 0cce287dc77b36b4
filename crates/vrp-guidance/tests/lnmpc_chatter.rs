//! Closed-loop command smoothness of the LNMPC in the paper's scenario (ii) (time-varying current,
//! LNMPC + AEKF + NASMC, 370 s): the default (smooth) formulation issues surge-speed references the
//! vehicle can follow, and the paper's exact Eq. (39) does not — so the bound below separates the two.

use vrp_guidance::metrics::{MetricsSettings, RunMetrics};
use vrp_guidance::scenario::Scenario;
use vrp_guidance::sim::MemoryRecorder;
use vrp_guidance::solver::{Formulation, LnmpcSettings};

fn run(law: &str, lnmpc: Option<LnmpcSettings>) -> (Scenario, RunMetrics) {
    let mut scn = Scenario::preset("paper-varying-current").unwrap();
    scn.guidance.law = law.into();
    match lnmpc {
        Some(l) => scn.guidance.lnmpc = l,
        None => scn.observer.kind = "none".into(), // VRP-PI as in the study (no observer)
    }
    let mut sim = scn.build().unwrap();
    let mut rec = MemoryRecorder::default();
    sim.run_for(scn.duration, &mut rec).unwrap();
    let m = RunMetrics::compute(&rec.samples, &MetricsSettings::default()).unwrap();
    (scn, m)
}

#[test]
fn smooth_lnmpc_commands_are_followable_in_scenario_ii_and_the_papers_are_not() {
    let (scn, smooth) = run("lnmpc", Some(LnmpcSettings::default()));
    assert_eq!(scn.guidance.lnmpc.formulation, Formulation::Smooth);
    let (_, paper) = run("lnmpc", Some(LnmpcSettings::paper()));
    let (_, pi) = run("vrp-pi", None);

    // The bound on one step's change of the surge-speed reference (after the 30 s transient the
    // chatter index leaves out): the largest change of surge speed the vehicle itself can make in one
    // guidance period. From the surge equation m11·u̇ = τ_X − (damping, Coriolis), with the thrust at
    // its limit and nothing else helping, |Δu| ≤ τ_X,max·Δt / m11. A reference that moves further in
    // one step is one the inner loop cannot follow: it saturates the thruster and stores the
    // difference in its error (what the paper's formulation does in bursts, docs/solver.md).
    let vehicle = scn.vehicle.params().unwrap();
    let dt = scn.rates.guidance_dt;
    let du_max = vehicle.surge_force_max * dt / vehicle.m11;
    assert!((0.03..0.05).contains(&du_max), "{du_max}"); // Blucy: 100 N · 0.1 s / 241.9 kg
    assert!(
        smooth.chatter_max_du_ref <= du_max,
        "smooth: max |Δu_ref| = {} m/s > {du_max} m/s",
        smooth.chatter_max_du_ref
    );
    assert_eq!(smooth.chatter_jumps_u_ref, 0.0);
    assert!(
        paper.chatter_max_du_ref > du_max,
        "the paper's Eq. (39) no longer bursts (max |Δu_ref| = {}): revisit docs/solver.md",
        paper.chatter_max_du_ref
    );
    // The force the thruster sees: no more step-to-step change than twice VRP-PI's in the same
    // scenario (a ratio in the same run, the target; VRP-PI is a smooth static law, so its
    // RMS Δτ_X is what the NASMC inner loop does with a smooth reference under this current), and
    // no more time at the thrust limit than VRP-PI's plus one point.
    assert!(
        smooth.chatter_rms_dtau_x <= 2.0 * pi.chatter_rms_dtau_x,
        "RMS Δτ_X {} N > 2 × VRP-PI's {} N",
        smooth.chatter_rms_dtau_x,
        pi.chatter_rms_dtau_x
    );
    assert!(
        smooth.sat_fraction_surge <= pi.sat_fraction_surge + 0.01,
        "τ_X saturated {} of the run (VRP-PI {})",
        smooth.sat_fraction_surge,
        pi.sat_fraction_surge
    );
    assert_eq!(smooth.fallbacks, 0);
}
