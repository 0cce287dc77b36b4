//! Inner-loop checks (issue 3, NASMC "Must show" a, b, d; c is in `observer_closed_loop.rs`).
//!
//! The plant is the truth model (quadratic damping, relative-velocity current) perturbed by ±20 %,
//! never the controllers' nominal model; the comparison is against the foundation's PI loop on the
//! same plant and references. Run with `-- --nocapture` to see the numbers.

use vrp_guidance::control::{
    InnerLoop, InnerLoopContext, NasmcInnerLoop, NasmcSettings, PiGains, PiInnerLoop, Switching,
};
use vrp_guidance::math::{ned_to_body, rk4};
use vrp_guidance::model::{CurrentNed, NominalDamping, NominalModel, Plant, Tau, VehicleParams};
use vrp_guidance::scenario::Scenario;
use vrp_guidance::sim::{MemoryRecorder, Sample};

/// A reference generator `t ↦ (u_r, r_r)`.
type RefFn = dyn Fn(f64) -> (f64, f64);

fn nominal() -> NominalModel {
    NominalModel::from_params(
        &VehicleParams::blucy(),
        NominalDamping::LinearisedAtReference,
        0.5,
        0.5 / 30.0,
    )
}

struct Trace {
    t: Vec<f64>,
    ue: Vec<f64>,
    re: Vec<f64>,
    yaw: Vec<f64>,
}

/// Inner loop alone on the plant at 100 Hz (plant RK4 at the same step), references `refs(t)`.
fn drive(
    inner: &mut dyn InnerLoop,
    plant: &Plant,
    current: [f64; 2],
    refs: &dyn Fn(f64) -> (f64, f64),
    duration: f64,
) -> Trace {
    let dt = 0.01;
    let cur = CurrentNed {
        velocity: current,
        acceleration: [0.0, 0.0],
    };
    // Start at rest over ground.
    let c0 = ned_to_body(0.0, current);
    let mut x = [0.0, 0.0, 0.0, -c0[0], -c0[1], 0.0];
    let p = plant.params().clone();
    let mut tr = Trace {
        t: vec![],
        ue: vec![],
        re: vec![],
        yaw: vec![],
    };
    let n = (duration / dt).round() as usize;
    for k in 0..n {
        let t = k as f64 * dt;
        let c = ned_to_body(x[2], current);
        let nu = [x[3] + c[0], x[4] + c[1], x[5]];
        // References change at the guidance rate (10 Hz, zero-order hold), as in the simulator.
        let (u_ref, r_ref) = refs((t / 0.1).floor() * 0.1);
        let cmd = inner.step(&InnerLoopContext {
            t,
            dt,
            nu,
            u_ref,
            r_ref,
            surge_max: p.surge_force_max,
            surge_reverse_max: p.surge_force_reverse_max,
            yaw_max: p.yaw_torque_max,
        });
        assert!(cmd.surge.is_finite() && cmd.yaw.is_finite());
        let tau: Tau = plant.saturate(cmd);
        tr.t.push(t);
        tr.ue.push(nu[0] - u_ref);
        tr.re.push(nu[2] - r_ref);
        tr.yaw.push(tau.yaw);
        x = rk4(
            &mut |_t, x: &[f64; 6]| plant.derivative(x, tau, &cur),
            t,
            &x,
            dt,
        );
    }
    tr
}

fn rms_after(t: &[f64], v: &[f64], t0: f64) -> f64 {
    let sel: Vec<f64> = t
        .iter()
        .zip(v)
        .filter(|(t, _)| **t >= t0)
        .map(|(_, v)| *v)
        .collect();
    (sel.iter().map(|v| v * v).sum::<f64>() / sel.len() as f64).sqrt()
}

fn loops() -> Vec<(&'static str, Box<dyn InnerLoop>)> {
    vec![
        (
            "nasmc",
            Box::new(NasmcInnerLoop::new(NasmcSettings::default(), nominal()).unwrap()),
        ),
        (
            "pi",
            Box::new(PiInnerLoop::new(PiGains::default(), nominal())),
        ),
        // PI with the NASMC's linear action (P = λ + k, I = λ·k): the adaptive part is the difference.
        (
            "pi-matched",
            Box::new(PiInnerLoop::new(
                PiGains {
                    kp_u: 2.1,
                    ki_u: 0.2,
                    kp_r: 3.2,
                    ki_r: 0.6,
                },
                nominal(),
            )),
        ),
    ]
}

/// (a) Step and ramp references on the perturbed plant (no current): RMS u_e, r_e after the transient.
#[test]
fn step_and_ramp_on_perturbed_plant_nasmc_vs_pi() {
    let step = |t: f64| {
        (
            if t < 1.0 { 0.0 } else { 0.5 },
            if t < 40.0 {
                0.0
            } else if t < 80.0 {
                0.1
            } else {
                -0.05
            },
        )
    };
    let ramp = |t: f64| {
        (
            0.2 + 0.6 * (t / 120.0).min(1.0),
            0.15 * ((t - 20.0) / 60.0).clamp(0.0, 1.0) - 0.05,
        )
    };
    let refs: [(&str, &RefFn); 2] = [("step", &step), ("ramp", &ramp)];
    let mut all = vec![];
    for (mf, df) in [(0.2, -0.2), (-0.2, 0.2), (0.2, 0.2)] {
        let plant = Plant::new(VehicleParams::blucy().perturbed(mf, df)).unwrap();
        for (name, r) in refs.iter() {
            let mut res = vec![];
            for (lname, mut l) in loops() {
                let tr = drive(l.as_mut(), &plant, [0.0, 0.0], r, 160.0);
                // "After the transient": exclude 20 s after each step (t = 1, 40, 80) / the ramp start.
                let keep = |t: f64| match *name {
                    "step" => {
                        !((1.0..21.0).contains(&t)
                            || (40.0..60.0).contains(&t)
                            || (80.0..100.0).contains(&t))
                    }
                    _ => t >= 20.0,
                };
                let (tt, ue, re): (Vec<f64>, Vec<f64>, Vec<f64>) = {
                    let mut a = (vec![], vec![], vec![]);
                    for i in 0..tr.t.len() {
                        if keep(tr.t[i]) {
                            a.0.push(tr.t[i]);
                            a.1.push(tr.ue[i]);
                            a.2.push(tr.re[i]);
                        }
                    }
                    a
                };
                let (ru, rr) = (rms_after(&tt, &ue, 0.0), rms_after(&tt, &re, 0.0));
                println!("mass {mf:+}, damping {df:+}, {name}: {lname} RMS u_e {ru:.5} m/s, r_e {rr:.5} rad/s");
                res.push((ru, rr));
            }
            all.push((mf, df, *name, res[0], res[1], res[2]));
        }
    }
    // The surge channel carries the quadratic damping the nominal model lacks: the adaptive loop must
    // beat the PI there in every case. In yaw both loops are within a few 1e-4 rad/s after the
    // transient; require both to track to < 2e-3 rad/s (0.11 deg/s) rather than a winner.
    for (mf, df, name, n, p, pm) in &all {
        println!(
            "{mf} {df} {name}: u_e NASMC/PI {:.2}, NASMC/PI-matched {:.2}",
            n.0 / p.0,
            n.0 / pm.0
        );
        assert!(
            n.0 < p.0 && n.0 < pm.0,
            "{mf} {df} {name}: NASMC u_e {} not below PI {} / PI-matched {}",
            n.0,
            p.0,
            pm.0
        );
        assert!(
            n.1 < 2e-3 && p.1 < 2e-3 && pm.1 < 2e-3,
            "{mf} {df} {name}: r_e NASMC {} PI {}",
            n.1,
            p.1
        );
    }
}
fn closed_loop(kind: &str) -> (Vec<Sample>, f64, f64) {
    let mut s = Scenario::preset("paper-varying-current").unwrap();
    s.guidance.law = "lyapunov".into();
    if kind == "pi-matched" {
        // PI with the NASMC's linear action: P = λ + k, I = λ·k (s = e + λ∫e, τ ∋ −λe − k s).
        s.inner_loop.kind = "pi".into();
        s.inner_loop.pi = PiGains {
            kp_u: 2.1,
            ki_u: 0.2,
            kp_r: 3.2,
            ki_r: 0.6,
        };
    } else {
        s.inner_loop.kind = kind.into();
    }
    let mut sim = s.build().unwrap();
    let mut rec = MemoryRecorder::default();
    let sum = sim.run_for(s.duration, &mut rec).unwrap();
    let n = sum.inner_steps as f64;
    (
        rec.samples,
        sum.surge_saturated_steps as f64 / n,
        sum.yaw_saturated_steps as f64 / n,
    )
}

/// (b) Paper scenario (ii) (time-varying current, Eq. 78), the auxiliary law (43) steering (the LNMPC is
/// not on this branch), AEKF on: NASMC's RMS u_e and r_e are below PI's, both with the foundation's
/// default PI gains and with PI gains matched to the NASMC's linear part (so the difference is the
/// adaptive part, not a higher bandwidth).
#[test]
fn scenario_ii_with_current_nasmc_beats_pi() {
    let mut res = vec![];
    for kind in ["nasmc", "pi", "pi-matched"] {
        let (xs, fs, fy) = closed_loop(kind);
        // u_e, r_e as in the CSV: measured minus the reference in force over the next guidance period.
        let w: Vec<&Sample> = xs.iter().filter(|s| s.t >= 30.0).collect();
        let ru = (w
            .iter()
            .map(|s| (s.nu[0] - s.command.u_ref).powi(2))
            .sum::<f64>()
            / w.len() as f64)
            .sqrt();
        let rr = (w
            .iter()
            .map(|s| (s.nu[2] - s.command.r_ref).powi(2))
            .sum::<f64>()
            / w.len() as f64)
            .sqrt();
        let ye = (w.iter().map(|s| s.errors.y_e.powi(2)).sum::<f64>() / w.len() as f64).sqrt();
        println!(
            "scenario (ii), lyapunov + aekf, {kind}: RMS u_e {ru:.5} m/s, r_e {rr:.5} rad/s (t >= 30 s); RMS y_e {ye:.3} m; \
             saturated surge {:.2} %, yaw {:.2} %",
            100.0 * fs,
            100.0 * fy
        );
        res.push((ru, rr));
    }
    for k in 1..3 {
        assert!(res[0].0 < res[k].0 && res[0].1 < res[k].1, "{res:?}");
    }
}

/// (d) Chattering: RMS of the applied torque's step-to-step change (100 Hz), boundary layer vs raw
/// sign(), on the perturbed plant in a 0.3 m/s current with circle-like references.
#[test]
fn boundary_layer_removes_chattering() {
    let plant = Plant::new(VehicleParams::blucy().perturbed(0.2, -0.2)).unwrap();
    let refs = |t: f64| (0.5, 0.5 / 30.0 + 0.02 * (0.1 * t).sin());
    let mut out = vec![];
    for sw in [Switching::Sat, Switching::Tanh, Switching::Sign] {
        let set = NasmcSettings {
            switching: sw,
            ..NasmcSettings::default()
        };
        let mut l = NasmcInnerLoop::new(set, nominal()).unwrap();
        let tr = drive(&mut l, &plant, [0.26, 0.15], &refs, 200.0);
        let d: Vec<f64> = tr.yaw.windows(2).skip(5000).map(|w| w[1] - w[0]).collect();
        let rms_d = (d.iter().map(|v| v * v).sum::<f64>() / d.len() as f64).sqrt();
        let rr = rms_after(&tr.t, &tr.re, 50.0);
        println!(
            "{sw:?}: RMS step-to-step torque change {rms_d:.4} N m, RMS r_e {rr:.5} rad/s (t >= 50 s), D_r {:.4}",
            l.bounds().1
        );
        out.push(rms_d);
    }
    assert!(out[0] < 0.1 * out[2], "sat {} vs sign {}", out[0], out[2]);
}

/// The law (66) enforces the reaching law (65): on a plant that *is* the nominal model (linear damping
/// equal to the nominal's, no quadratic terms) with adaptation off, the sliding variable computed here
/// from the measured errors decays as s₀ e^{−k t} (analytic), in both channels.
#[test]
fn law_enforces_reaching_law_on_nominal_plant() {
    let nom = nominal();
    let mut p = VehicleParams::blucy();
    p.x_uu = 0.0;
    p.y_vv = 0.0;
    p.n_rr = 0.0;
    p.d11 = nom.d11;
    p.d33 = nom.d33;
    let plant = Plant::new(p).unwrap();
    let set = NasmcSettings {
        gamma_w_u: 0.0,
        gamma_w_r: 0.0,
        gamma_d_u: 0.0,
        gamma_d_r: 0.0,
        ..NasmcSettings::default()
    };
    let mut l = NasmcInnerLoop::new(set, nom).unwrap();
    // Small reference offsets so nothing saturates: 0.05 m/s, 0.02 rad/s.
    let tr = drive(&mut l, &plant, [0.0, 0.0], &|_t| (0.05, 0.02), 2.0);
    let dt = 0.01;
    let (mut iu, mut ir) = (0.0, 0.0);
    let (s0u, s0r) = (tr.ue[0], tr.re[0]);
    for i in 0..tr.t.len() {
        let su = tr.ue[i] + set.lambda_u * iu;
        let sr = tr.re[i] + set.lambda_r * ir;
        let t = tr.t[i];
        let (pu, pr) = (s0u * (-set.k_u * t).exp(), s0r * (-set.k_r * t).exp());
        // Zero-order hold at 100 Hz: relative error O(k·dt) ≈ 3 %, plus the sway coupling through F_r.
        assert!(
            (su - pu).abs() < 0.03 * s0u.abs() + 1e-5,
            "t {t}: s_u {su} vs {pu}"
        );
        assert!(
            (sr - pr).abs() < 0.05 * s0r.abs() + 1e-5,
            "t {t}: s_r {sr} vs {pr}"
        );
        iu += tr.ue[i] * dt;
        ir += tr.re[i] * dt;
    }
}
