//! Closed-loop command smoothness of the LNMPC (LNMPC + AEKF + NASMC, 370 s): the default (smooth)
//! formulation issues surge-speed references the vehicle can follow — in the paper's scenario (ii)
//! and at the robustness sweeps' worst points (strong currents, `docs/solver.md`, "Strong
//! currents") — and the paper's exact Eq. (39) does not, so the bounds below separate the two.
//!
//! The full sweep (every V_c of both current types, as `vrpg reproduce` runs it) is behind
//! `--ignored` (≈ 10 s release, a few minutes in the test profile):
//! `cargo test --release -p vrp-guidance --test lnmpc_chatter -- --ignored --nocapture`.

use vrp_guidance::metrics::{MetricsSettings, RunMetrics};
use vrp_guidance::scenario::Scenario;
use vrp_guidance::sim::MemoryRecorder;
use vrp_guidance::solver::{Formulation, LnmpcSettings, SideslipPrediction};

fn run(
    preset: &str,
    vc: Option<f64>,
    law: &str,
    lnmpc: Option<LnmpcSettings>,
) -> (Scenario, RunMetrics) {
    let mut scn = Scenario::preset(preset).unwrap();
    if let Some(v) = vc {
        scn.current = scn.current.with_speed(v); // as the study's sweep does
    }
    scn.guidance.law = law.into();
    match lnmpc {
        Some(l) => scn.guidance.lnmpc = l,
        None => scn.observer.kind = "none".into(), // VRP-PI as in the study (no observer)
    }
    let mut sim = scn.build().unwrap();
    let mut rec = MemoryRecorder::default();
    sim.run_for(scn.duration, &mut rec).unwrap();
    let metrics = RunMetrics::compute(&rec.samples, &MetricsSettings::default()).unwrap();
    (scn, metrics)
}

/// The bound on one step's change of the surge-speed reference (after the 30 s transient the
/// chatter index leaves out): the largest change of surge speed the vehicle itself can make in one
/// guidance period. From the surge equation m11·u̇ = τ_X − (damping, Coriolis), with the thrust at
/// its limit and nothing else helping, |Δu| ≤ τ_X,max·Δt / m11. A reference that moves further in
/// one step is one the inner loop cannot follow: it saturates the thruster and stores the
/// difference in its error (what the paper's formulation does in bursts, docs/solver.md).
fn du_max(scn: &Scenario) -> f64 {
    let vehicle = scn.vehicle.params().unwrap();
    let du = vehicle.surge_force_max * scn.rates.guidance_dt / vehicle.m11;
    assert!((0.03..0.05).contains(&du), "{du}"); // Blucy: 100 N · 0.1 s / 241.9 kg
    du
}

/// The absolute floor of the RMS Δτ_X criterion: the RMS step change of the smoothest force signal
/// that still uses the whole surge-force range within the evaluated window — one straight ramp from
/// full reverse to full ahead thrust over the window after the transient, whose every step is
/// (τ_X,max + τ_X,rev,max)·δ / (T − transient). A force whose RMS change per step is below that
/// moves, on average, more slowly than one sweep of the actuator's range per run: it is a settling
/// or a slow manoeuvre, not chatter, and comparing two such values by their ratio says nothing
/// (docs/solver.md, "Strong currents": at V_c = 0 both laws are settling onto the circle, 0.0017 vs
/// 0.0008 N). Blucy, 370 s: 200 N · 0.1 s / 340 s = 0.059 N; it raises the bound above 2× VRP-PI's
/// only where VRP-PI's own value is below 0.029 N (the constant current up to 0.25 m/s, and V_c = 0).
fn dtau_x_floor(scn: &Scenario) -> f64 {
    let vehicle = scn.vehicle.params().unwrap();
    let window = scn.duration - MetricsSettings::default().transient;
    (vehicle.surge_force_max + vehicle.surge_force_reverse_max) * scn.rates.guidance_dt / window
}

#[test]
fn smooth_lnmpc_commands_are_followable_in_scenario_ii_and_the_papers_are_not() {
    let preset = "paper-varying-current";
    let (scn, smooth) = run(preset, None, "lnmpc", Some(LnmpcSettings::default()));
    assert_eq!(scn.guidance.lnmpc.formulation, Formulation::Smooth);
    let (_, paper) = run(preset, None, "lnmpc", Some(LnmpcSettings::paper()));
    let (_, pi) = run(preset, None, "vrp-pi", None);
    let (smooth, paper, pi) = (&smooth, &paper, &pi);
    let du_max = du_max(&scn);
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

/// The checks of one sweep point: the smooth LNMPC's |Δu_ref| within the vehicle's bound (which its
/// stage-0 rate box enforces, up to rounding), no jump, RMS Δτ_X ≤ 2× VRP-PI's or the absolute
/// floor [`dtau_x_floor`] when `ratio` is set,
/// no more time at the thrust limit after the transient than VRP-PI's plus one point when
/// `saturation` is set, no fallback;
/// with `contrast`, also the paper's formulation above the bound (so the check can fail). Returns
/// the failures and the point's row (RMS Δτ_X ×VRP-PI, max |Δu_ref|, τ_X saturated whole run and
/// after the transient, VRP-PI's after the transient, IAE x+y).
fn check_point(
    preset: &str,
    vc: f64,
    ratio: bool,
    saturation: bool,
    contrast: bool,
) -> (Vec<String>, String) {
    let (scn, smooth) = run(preset, Some(vc), "lnmpc", Some(LnmpcSettings::default()));
    let (_, pi) = run(preset, Some(vc), "vrp-pi", None);
    let (du_max, floor) = (du_max(&scn), dtau_x_floor(&scn));
    assert!((0.05..0.07).contains(&floor), "{floor}"); // Blucy, 370 s: 200 N · 0.1 s / 340 s
    let (s, v) = (&smooth, &pi);
    let at = format!("{preset} at V_c = {vc:.2} m/s");
    let mut fail = Vec::new();
    let mut check = |ok: bool, what: String| {
        if !ok {
            fail.push(format!("{at}: {what}"));
        }
    };
    check(
        s.chatter_max_du_ref <= du_max + 1e-9,
        format!("max |Δu_ref| = {} m/s > {du_max} m/s", s.chatter_max_du_ref),
    );
    check(
        s.chatter_jumps_u_ref == 0.0,
        format!("jumps {}", s.chatter_jumps_u_ref),
    );
    if ratio {
        check(
            s.chatter_rms_dtau_x <= (2.0 * v.chatter_rms_dtau_x).max(floor),
            format!(
                "RMS Δτ_X {} N > 2 × VRP-PI's {} N and > the floor {floor} N",
                s.chatter_rms_dtau_x, v.chatter_rms_dtau_x
            ),
        );
    }
    check(
        !saturation
            || s.sat_fraction_surge_after_transient <= v.sat_fraction_surge_after_transient + 0.01,
        format!(
            "τ_X saturated {} of the steps after the transient (VRP-PI {})",
            s.sat_fraction_surge_after_transient, v.sat_fraction_surge_after_transient
        ),
    );
    check(s.fallbacks == 0, format!("{} fallbacks", s.fallbacks));
    if contrast {
        let (_, paper) = run(preset, Some(vc), "lnmpc", Some(LnmpcSettings::paper()));
        check(
            paper.chatter_max_du_ref > du_max,
            format!(
                "the paper's Eq. (39) no longer exceeds the bound ({})",
                paper.chatter_max_du_ref
            ),
        );
    }
    let row = format!(
        "| {preset} | {vc:.2} | {:.2} ({:.4} / {:.4} N) | {:.3} | {:.2} | {:.2} | {:.2} | {:.2} |",
        s.chatter_rms_dtau_x / v.chatter_rms_dtau_x,
        s.chatter_rms_dtau_x,
        v.chatter_rms_dtau_x,
        s.chatter_max_du_ref,
        100.0 * s.sat_fraction_surge,
        100.0 * s.sat_fraction_surge_after_transient,
        100.0 * v.sat_fraction_surge_after_transient,
        s.iae()
    );
    (fail, row)
}

#[test]
fn smooth_lnmpc_commands_are_followable_at_the_sweeps_worst_points() {
    // The points where earlier defaults failed worst (docs/solver.md, "Strong currents" and
    // "Sideslip as a drift"): constant current 0.40 m/s (RMS Δτ_X 3.3× VRP-PI's), varying current
    // 0.45 m/s (a single u_ref step of 0.32 m/s) and 0.40 m/s (2.5× and 5.9 % of the steps at full
    // thrust after the transient while β̂ was held as an angle).
    let mut fail = check_point("paper-constant-current", 0.40, true, true, true).0;
    fail.extend(check_point("paper-varying-current", 0.45, true, true, true).0);
    fail.extend(check_point("paper-varying-current", 0.40, true, true, true).0);
    assert!(fail.is_empty(), "{fail:#?}");
}

#[test]
fn the_drift_prediction_is_what_meets_the_bounds_at_the_varying_currents_040() {
    // The contrast that makes the point above a test of the drift prediction: the same smooth
    // formulation with the paper's sideslip model (β̂ held as an angle, Eq. 36) exceeds both bounds
    // there (docs/solver.md, "Sideslip as a drift").
    let preset = "paper-varying-current";
    let angle = LnmpcSettings {
        sideslip_prediction: SideslipPrediction::Angle,
        ..LnmpcSettings::default()
    };
    let (_, a) = run(preset, Some(0.40), "lnmpc", Some(angle));
    let (_, pi) = run(preset, Some(0.40), "vrp-pi", None);
    assert!(
        a.chatter_rms_dtau_x > 2.0 * pi.chatter_rms_dtau_x,
        "{} vs VRP-PI {}",
        a.chatter_rms_dtau_x,
        pi.chatter_rms_dtau_x
    );
    assert!(
        a.sat_fraction_surge_after_transient > pi.sat_fraction_surge_after_transient + 0.01,
        "{} vs VRP-PI {}",
        a.sat_fraction_surge_after_transient,
        pi.sat_fraction_surge_after_transient
    );
}

#[test]
#[ignore = "the full sweep: 22 points × 2 runs of 370 s"]
fn smooth_lnmpc_commands_along_both_sweeps() {
    // Every point of both sweeps, every bound (V_c = 0 against the floor, `dtau_x_floor`).
    let mut fail = Vec::new();
    println!("| sweep | V_c (m/s) | RMS Δτ_X ×VRP-PI | max |Δu_ref| (m/s) | τ_X sat (%) | after 30 s (%) | VRP-PI after 30 s (%) | IAE x+y (s) |");
    for preset in ["paper-constant-current", "paper-varying-current"] {
        for i in 0..=10 {
            let vc = 0.05 * i as f64;
            let (f, row) = check_point(preset, vc, true, true, false);
            println!("{row}");
            fail.extend(f);
        }
    }
    assert!(fail.is_empty(), "{fail:#?}");
}
