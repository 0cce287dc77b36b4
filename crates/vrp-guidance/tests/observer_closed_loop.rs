//! Closed-loop checks of the AEKF sideslip observer (issue 3, "Must show" a, b, d).
//!
//! Independent references: the analytic steady crab angle on a straight line in a cross current
//! (atan(V_c/U_d): relative sway vanishes at r = 0, so the nose points along the water-relative
//! velocity), the true crab angle atan2(v, u) from the plant, and — for the lag — the exponentially
//! weighted least-squares reading of (25b, 25e): in steady state S_β θ̃ forgets at ρ_β, so θ̂ is a
//! first-order low-pass (rate ρ_β) of the true θ. The predicted lag is that filter's lag, computed here
//! from the true signal alone, without the observer.
//!
//! Run with `cargo test -p vrp-guidance --test observer_closed_loop -- --nocapture` to see the numbers.

use vrp_guidance::observer::AekfParametrisation;
use vrp_guidance::scenario::{CurrentConfig, PathConfig, Scenario};
use vrp_guidance::sim::{MemoryRecorder, Sample};

fn run(s: &Scenario) -> Vec<Sample> {
    let mut sim = s.build().expect("scenario builds");
    let mut rec = MemoryRecorder::default();
    sim.run_for(s.duration, &mut rec).expect("run completes");
    rec.samples
}

fn straight_line(p: AekfParametrisation) -> Scenario {
    let mut s = Scenario::preset("paper-constant-current").unwrap();
    s.name = "line-cross-current".into();
    s.duration = 300.0;
    s.path = PathConfig::Line {
        start: [0.0, 0.0],
        course_deg: 0.0,
        zeta0: 0.0,
    };
    s.initial.x = 0.0;
    s.initial.y = 3.0;
    s.current = CurrentConfig::Constant {
        speed: 0.3,
        direction_deg: 90.0,
    };
    s.guidance.law = "lyapunov".into();
    s.observer.aekf.parametrisation = p;
    s
}

/// (a) Straight line, 0.3 m/s cross current, auxiliary law steering: β̂ converges to the crab angle.
#[test]
fn straight_line_cross_current_beta_hat_converges_to_crab_angle() {
    let analytic = (0.3f64 / 0.5).atan();
    for p in [AekfParametrisation::TanBeta, AekfParametrisation::Paper] {
        let xs = run(&straight_line(p));
        let err: Vec<(f64, f64)> = xs
            .iter()
            .map(|s| (s.t, (s.beta_hat.unwrap() - s.beta_true).abs().to_degrees()))
            .collect();
        // Settling time: last time the error was above 0.5°.
        let settle = err
            .iter()
            .filter(|(_, e)| *e > 0.5)
            .map(|(t, _)| *t)
            .fold(0.0, f64::max);
        let last: Vec<&Sample> = xs.iter().filter(|s| s.t >= 240.0).collect();
        let mae = last
            .iter()
            .map(|s| (s.beta_hat.unwrap() - s.beta_true).abs())
            .sum::<f64>()
            / last.len() as f64;
        let mean_true = last.iter().map(|s| s.beta_true).sum::<f64>() / last.len() as f64;
        let mean_hat = last.iter().map(|s| s.beta_hat.unwrap()).sum::<f64>() / last.len() as f64;
        println!(
            "{p:?}: settling (0.5 deg) {settle:.1} s, last-60 s MAE {:.3} deg, mean beta_true {:.3} deg, \
             mean beta_hat {:.3} deg, analytic atan(Vc/Ud) {:.3} deg",
            mae.to_degrees(),
            mean_true.to_degrees(),
            mean_hat.to_degrees(),
            analytic.to_degrees()
        );
        // The plant's own crab angle agrees with the analytic one (checks the setup, not the observer).
        assert!((mean_true - analytic).abs().to_degrees() < 0.5);
        if p == AekfParametrisation::TanBeta {
            assert!(
                mae.to_degrees() < 0.5,
                "last-60 s MAE {} deg",
                mae.to_degrees()
            );
            assert!((mean_hat - analytic).abs().to_degrees() < 0.5);
            assert!(settle < 200.0, "settling {settle} s");
        }
    }
}

/// Cross-correlation lag (s) of `y` behind `x` (both sampled at `dt`), searched over [0, max_lag].
fn xcorr_lag(x: &[f64], y: &[f64], dt: f64, max_lag: f64) -> f64 {
    let n = x.len();
    let mx = x.iter().sum::<f64>() / n as f64;
    let my = y.iter().sum::<f64>() / n as f64;
    let kmax = (max_lag / dt) as usize;
    let mut best = (0, f64::NEG_INFINITY);
    for k in 0..=kmax {
        let mut c = 0.0;
        for i in 0..n - k {
            c += (x[i] - mx) * (y[i + k] - my);
        }
        c /= (n - k) as f64;
        if c > best.1 {
            best = (k, c);
        }
    }
    best.0 as f64 * dt
}

/// First-order low-pass with rate ρ (exact discretisation, zero-order hold): the EWLS prediction.
fn low_pass(x: &[f64], rho: f64, dt: f64) -> Vec<f64> {
    let a = (-rho * dt).exp();
    let mut y = x[0];
    x.iter()
        .map(|v| {
            y = a * y + (1.0 - a) * v;
            y
        })
        .collect()
}

/// (b) The paper's circle under the constant current and under Eq. 78: MAE and lag of β̂ behind β,
/// against the lag of a ρ_β low-pass of the true signal (module docs).
#[test]
fn circle_lag_matches_forgetting_rate() {
    for preset in ["paper-constant-current", "paper-varying-current"] {
        for p in [AekfParametrisation::TanBeta, AekfParametrisation::Paper] {
            let mut s = Scenario::preset(preset).unwrap();
            // Three laps (377 s each at U_d = 0.5 m/s): the crab angle under the constant current is
            // periodic in the lap, and a cross-correlation over less than one period is biased.
            s.duration = 3.0 * 377.0;
            s.observer.aekf.parametrisation = p;
            let xs = run(&s);
            let dt = s.rates.guidance_dt;
            // Skip the approach transient (the vehicle reaches the circle within ≈ 60 s).
            let w: Vec<&Sample> = xs.iter().filter(|s| s.t >= 100.0).collect();
            // Unwrapped-safe: crab angles stay within ±90°, compare directly.
            let bt: Vec<f64> = w.iter().map(|s| s.beta_true).collect();
            let bh: Vec<f64> = w.iter().map(|s| s.beta_hat.unwrap()).collect();
            let mae = bt.iter().zip(&bh).map(|(a, b)| (a - b).abs()).sum::<f64>() / bt.len() as f64;
            let lag = xcorr_lag(&bt, &bh, dt, 60.0);
            // Prediction from the true signal only: filter θ = tan β (or β) at ρ_β.
            let theta: Vec<f64> = match p {
                AekfParametrisation::TanBeta => bt.iter().map(|b| b.tan()).collect(),
                AekfParametrisation::Paper => bt.clone(),
            };
            // Filter from the start of the run so the filter state is settled at t = 100 s.
            let all_theta: Vec<f64> = xs
                .iter()
                .map(|s| match p {
                    AekfParametrisation::TanBeta => s.beta_true.tan(),
                    AekfParametrisation::Paper => s.beta_true,
                })
                .collect();
            let lp_all = low_pass(&all_theta, s.observer.aekf.rho_beta, dt);
            let lp: Vec<f64> = lp_all[xs.len() - theta.len()..]
                .iter()
                .map(|v| match p {
                    AekfParametrisation::TanBeta => v.atan(),
                    AekfParametrisation::Paper => *v,
                })
                .collect();
            let lag_pred = xcorr_lag(&bt, &lp, dt, 60.0);
            let mae_lp =
                bt.iter().zip(&lp).map(|(a, b)| (a - b).abs()).sum::<f64>() / bt.len() as f64;
            let max_true = bt.iter().fold(0.0f64, |a, b| a.max(b.abs()));
            println!(
                "{preset} {p:?}: |beta_true| max {:.1} deg, MAE {:.2} deg, lag {lag:.1} s; \
                 rho_beta low-pass of the truth: lag {lag_pred:.1} s, MAE {:.2} deg (1/rho_beta = {:.0} s)",
                max_true.to_degrees(),
                mae.to_degrees(),
                mae_lp.to_degrees(),
                1.0 / s.observer.aekf.rho_beta
            );
            // For a pure sinusoid at the lap frequency ω = U_d/R the same filter delays by atan(ω/ρ)/ω.
            let (w_lap, rho) = (s.reference.ud / 30.0, s.observer.aekf.rho_beta);
            println!(
                "  first-order delay at the lap frequency: {:.1} s",
                (w_lap / rho).atan() / w_lap
            );
            if p == AekfParametrisation::TanBeta {
                assert!(
                    (lag - lag_pred).abs() <= 0.3 * lag_pred + 2.0,
                    "{preset}: lag {lag} s vs predicted {lag_pred} s"
                );
                assert!(lag <= 1.0 / s.observer.aekf.rho_beta + 2.0);
            }
        }
    }
}

/// (d) 24 h on the paper's varying-current circle: S_ε positive definite, S_β > 0, both bounded;
/// no NaN (the simulator stops with an error on any non-finite state). NASMC adaptive quantities
/// bounded too (issue 3 NASMC (c)). Slow: ≈ 30 s in the test profile (plus build) on a shared 2-core machine.
/// Run: `cargo test -p vrp-guidance --test observer_closed_loop -- --ignored --nocapture`.
#[test]
#[ignore]
fn day_long_run_keeps_gains_positive_definite_and_bounded() {
    let mut s = Scenario::preset("paper-varying-current").unwrap();
    s.duration = 86_400.0;
    s.rates.record_every = 10;
    // Start S_ε away from its equilibrium Σ/ρ_ε = 0.24 I (anisotropic), so boundedness is not trivial.
    s.observer.aekf.s_eps0 = Some([1.0, 0.05]);
    let mut sim = s.build().unwrap();
    let (mut min_eig, mut max_eig) = (f64::INFINITY, 0.0f64);
    let (mut min_sb, mut max_sb) = (f64::INFINITY, 0.0f64);
    let (mut max_adapt, mut max_s, mut max_xe) = (0.0f64, 0.0f64, 0.0f64);
    let mut n = 0u64;
    let mut rec = |x: &Sample| {
        let o = x.observer.unwrap();
        let m = o.s_eps;
        let tr = m[0][0] + m[1][1];
        let det = m[0][0] * m[1][1] - m[0][1] * m[1][0];
        let disc = (0.25 * tr * tr - det).max(0.0).sqrt();
        min_eig = min_eig.min(0.5 * tr - disc);
        max_eig = max_eig.max(0.5 * tr + disc);
        min_sb = min_sb.min(o.s_beta);
        max_sb = max_sb.max(o.s_beta);
        max_adapt = max_adapt.max(x.inner.adaptive_max);
        if x.t > 200.0 {
            // After the approach (at t = 0 the reference jumps to the box limit: |s_u| = 1).
            max_s = max_s.max(x.inner.s_u.abs()).max(x.inner.s_r.abs());
            max_xe = max_xe.max(x.errors.x_e.abs()).max(x.errors.y_e.abs());
        }
        assert!(x.beta_hat.unwrap().is_finite());
        n += 1;
    };
    let summary = sim.run_for(s.duration, &mut rec).expect("no NaN over 24 h");
    println!(
        "24 h: {n} samples; S_eps eigenvalues in [{min_eig:.4}, {max_eig:.4}], S_beta in [{min_sb:.4}, {max_sb:.4}]; \
         NASMC max |W|, D = {max_adapt:.4}, max |s| after 200 s = {max_s:.4}; max |x_e|,|y_e| after 200 s = {max_xe:.3} m; \
         saturated: surge {:.4} %, yaw {:.4} %",
        100.0 * summary.surge_saturated_steps as f64 / summary.inner_steps as f64,
        100.0 * summary.yaw_saturated_steps as f64 / summary.inner_steps as f64,
    );
    // S_ε stays between its initial eigenvalues and converges to Σ/ρ_ε = 0.24 I (skew A);
    // S_β ≤ max ΛᵀΣΛ/ρ_β.
    assert!(
        min_eig > 0.04 && max_eig <= 1.0 + 1e-9,
        "[{min_eig}, {max_eig}]"
    );
    let last = sim.last_sample().unwrap().observer.unwrap().s_eps;
    assert!(
        (last[0][0] - 0.24).abs() < 1e-9
            && (last[1][1] - 0.24).abs() < 1e-9
            && last[0][1].abs() < 1e-9
    );
    assert!(min_sb > 1e-3 && max_sb < 10.0);
    assert!(max_adapt.is_finite() && max_adapt <= 1.0);
    assert!(max_s < 1.0);
}
