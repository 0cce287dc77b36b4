//! The simulator's sensor models (`vrp_guidance::sensors`, docs/sensors.md) against what they claim:
//! perfect channels reproduce ideal sensors bit for bit; the noise has the stated mean (bias) and
//! standard deviation (checked against the Gaussian model's sampling distribution, not against
//! numbers the code produced); periods and latencies deliver exactly the true value of the stated
//! earlier instant; dropouts occur at the stated rate (binomial bounds); a dead position sensor ends
//! in the guidance system's safe command; a seed fixes the noise.

use vrp_guidance::math::ssa;
use vrp_guidance::scenario::Scenario;
use vrp_guidance::sensors::{ChannelModel, Navigation, SensorConfig, SensorModels};
use vrp_guidance::sim::{MemoryRecorder, RunSummary, Sample, Simulation};

/// Scenario (ii) with the Lyapunov law (cheap), `seconds` long, sensors `models`.
fn run(models: Option<SensorModels>, seed: u64, seconds: f64) -> (Vec<Sample>, RunSummary) {
    let mut scn = Scenario::preset("paper-varying-current").unwrap();
    scn.guidance.law = "lyapunov".into();
    scn.observer.kind = "aekf".into();
    scn.seed = seed;
    let mut parts = scn.parts().unwrap();
    parts.sensors = models;
    parts.sensor_seed = seed;
    let mut sim = Simulation::new(parts).unwrap();
    let mut rec = MemoryRecorder::default();
    let summary = sim.run_for(seconds, &mut rec).unwrap();
    (rec.samples, summary)
}

fn channel(period: f64, sigma: f64, latency: f64, dropout: f64) -> ChannelModel {
    ChannelModel {
        period,
        sigma,
        bias: 0.0,
        latency,
        dropout,
    }
}

#[test]
fn perfect_channels_at_the_guidance_period_reproduce_ideal_sensors_bit_for_bit() {
    let (ideal, _) = run(None, 0, 60.0);
    let (perfect, summary) = run(Some(SensorModels::ideal(0.1)), 0, 60.0);
    assert_eq!(ideal.len(), 600);
    assert_eq!(ideal.len(), perfect.len());
    assert_eq!(summary.held_steps, 0);
    for (a, b) in ideal.iter().zip(&perfect) {
        let m = b.measured.expect("a measurement at every guidance instant");
        assert_eq!((m.t, m.x, m.y, m.psi), (b.t, b.eta[0], b.eta[1], b.eta[2]));
        assert_eq!(m.ground_velocity, Some([b.nu[0], b.nu[1]]));
        assert_eq!(m.yaw_rate, Some(b.nu[2]));
        assert_eq!(
            *a,
            Sample {
                measured: None,
                ..*b
            },
            "t = {}",
            a.t
        );
    }
}

/// |mean − μ| within 5 standard errors and the sample standard deviation within 5 of its standard
/// errors (σ/√(2N), Gaussian) of σ.
fn assert_gaussian(name: &str, e: &[f64], mu: f64, sigma: f64) {
    let n = e.len() as f64;
    let mean = e.iter().sum::<f64>() / n;
    let sd = (e.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt();
    assert!(
        (mean - mu).abs() < 5.0 * sigma / n.sqrt(),
        "{name}: mean {mean}, expected {mu} ± {}",
        5.0 * sigma / n.sqrt()
    );
    assert!(
        (sd - sigma).abs() < 5.0 * sigma / (2.0 * n).sqrt(),
        "{name}: sd {sd}, expected {sigma}"
    );
}

#[test]
fn noise_has_the_stated_mean_and_standard_deviation() {
    let mut m = SensorModels::ideal(0.1);
    m.position.sigma = 0.7;
    m.heading.sigma = 0.2_f64.to_radians();
    m.velocity.sigma = 0.01;
    m.yaw_rate.sigma = 0.01_f64.to_radians();
    m.yaw_rate.bias = 0.05_f64.to_radians();
    let (s, _) = run(Some(m), 7, 300.0);
    assert_eq!(s.len(), 3000);
    let e = |f: &dyn Fn(&Sample) -> f64| s.iter().map(f).collect::<Vec<f64>>();
    let meas = |s: &Sample| s.measured.unwrap();
    assert_gaussian("x", &e(&|s| meas(s).x - s.eta[0]), 0.0, 0.7);
    assert_gaussian("y", &e(&|s| meas(s).y - s.eta[1]), 0.0, 0.7);
    assert_gaussian(
        "psi",
        &e(&|s| ssa(meas(s).psi - s.eta[2])),
        0.0,
        0.2_f64.to_radians(),
    );
    assert_gaussian(
        "u",
        &e(&|s| meas(s).ground_velocity.unwrap()[0] - s.nu[0]),
        0.0,
        0.01,
    );
    assert_gaussian(
        "v",
        &e(&|s| meas(s).ground_velocity.unwrap()[1] - s.nu[1]),
        0.0,
        0.01,
    );
    assert_gaussian(
        "r",
        &e(&|s| meas(s).yaw_rate.unwrap() - s.nu[2]),
        0.05_f64.to_radians(),
        0.01_f64.to_radians(),
    );
    // The x and y noise are independent: sample correlation within 5/√N of 0.
    let (ex, ey) = (e(&|s| meas(s).x - s.eta[0]), e(&|s| meas(s).y - s.eta[1]));
    let n = ex.len() as f64;
    let c = ex.iter().zip(&ey).map(|(a, b)| a * b).sum::<f64>() / n / (0.7 * 0.7);
    assert!(c.abs() < 5.0 / n.sqrt(), "corr(x, y) = {c}");
}

#[test]
fn periods_and_latencies_deliver_the_true_value_of_the_sampling_instant() {
    // 1 Hz position 0.3 s late, heading every 0.1 s, velocity 0.1 s late, yaw rate 0.5 s period;
    // no noise, so each delivered value is exactly the truth at its sampling instant.
    let m = SensorModels {
        position: channel(1.0, 0.0, 0.3, 0.0),
        heading: channel(0.1, 0.0, 0.0, 0.0),
        velocity: channel(0.1, 0.0, 0.1, 0.0),
        yaw_rate: channel(0.5, 0.0, 0.0, 0.0),
        navigation: Default::default(),
    };
    let (s, summary) = run(Some(m), 0, 30.0);
    // Rows are 0.1 s apart: row k is t = k/10.
    for (k, row) in s.iter().enumerate() {
        if k < 3 {
            // No position fix has arrived yet: nothing handed on, the system holds (safe command).
            assert!(row.measured.is_none(), "k = {k}");
            assert_eq!((row.command.u_ref, row.command.r_ref), (0.0, 0.0));
            continue;
        }
        let m = row.measured.expect("heading is fresh every step");
        let fix = 10 * ((k - 3) / 10); // newest fix: sampled at a whole second, 0.3 s before now
        assert_eq!((m.x, m.y), (s[fix].eta[0], s[fix].eta[1]), "k = {k}");
        assert_eq!(m.psi, row.eta[2]);
        assert_eq!(m.ground_velocity, Some([s[k - 1].nu[0], s[k - 1].nu[1]]));
        let expect_r = (k % 5 == 0).then_some(row.nu[2]);
        assert_eq!(m.yaw_rate, expect_r, "k = {k}");
    }
    assert_eq!(summary.held_steps, 3);
}

#[test]
fn dropouts_occur_at_the_stated_rate() {
    let p = 0.3;
    let mut m = SensorModels::ideal(0.1);
    m.velocity.dropout = p;
    m.position.dropout = p;
    let (s, _) = run(Some(m), 3, 300.0);
    // Guidance instants after the first delivered fix (before it, nothing is handed on).
    let rows: Vec<_> = s
        .iter()
        .filter_map(|r| r.measured.map(|m| (r, m)))
        .collect();
    let n = rows.len() as f64;
    assert!(n > 2990.0, "{n}");
    // Binomial(N, p): lost counts within 5 standard deviations of N p.
    let bound = 5.0 * (n * p * (1.0 - p)).sqrt();
    let lost_v = rows
        .iter()
        .filter(|(_, m)| m.ground_velocity.is_none())
        .count() as f64;
    assert!(
        (lost_v - n * p).abs() < bound,
        "{lost_v} velocity samples lost of {n}"
    );
    // A lost fix: the previous one is handed on (zero-order hold), so x differs from the truth.
    let lost_x = rows.iter().filter(|(r, m)| m.x != r.eta[0]).count() as f64;
    assert!((lost_x - n * p).abs() < bound, "{lost_x} fixes lost of {n}");
}

#[test]
fn a_dead_or_slow_position_sensor_ends_in_the_safe_command() {
    let mut dead = SensorModels::ideal(0.1);
    dead.position.dropout = 1.0;
    let (s, summary) = run(Some(dead), 0, 20.0);
    assert_eq!(summary.held_steps, 200);
    assert_eq!(summary.safe_command_steps, 200);
    assert!(s
        .iter()
        .all(|r| r.measured.is_none() && (r.command.u_ref, r.command.r_ref) == (0.0, 0.0)));

    // A fix every 5 s, stale after 2 s: the fix is handed on while it is ≤ 2 s old, then nothing;
    // the system holds its command for 2 s more, then outputs the safe command until the next fix.
    let mut slow = SensorModels::ideal(0.1);
    slow.position.period = 5.0;
    let (s, summary) = run(Some(slow), 0, 40.0);
    for (k, row) in s.iter().enumerate() {
        let age = (k % 50) as f64 / 10.0; // of the newest fix (s)
        assert_eq!(row.measured.is_some(), age <= 2.0 + 1e-9, "k = {k}");
        // The guidance system's last accepted measurement is the fix's last hand-on at age 2 s.
        let safe = age > 4.0 + 1e-9;
        if safe {
            assert_eq!(
                (row.command.u_ref, row.command.r_ref),
                (0.0, 0.0),
                "k = {k}"
            );
        }
    }
    // Per 5 s period: 29 instants handed nothing on (2.1 … 4.9 s), 9 of them safe (4.1 … 4.9 s).
    assert_eq!(summary.held_steps, 8 * 29);
    assert_eq!(summary.safe_command_steps, 8 * 9);
}

#[test]
fn a_seed_fixes_the_noise_and_another_seed_changes_it() {
    let m = SensorConfig::realistic().models();
    let (a, _) = run(Some(m), 11, 30.0);
    let (b, _) = run(Some(m), 11, 30.0);
    let (c, _) = run(Some(m), 12, 30.0);
    assert_eq!(a, b);
    let differ = a
        .iter()
        .zip(&c)
        .filter(|(x, y)| x.measured != y.measured)
        .count();
    assert!(differ > a.len() / 2, "{differ} of {} rows differ", a.len());
}

#[test]
fn sensor_fields_are_validated_naming_the_field() {
    let bad = |f: &dyn Fn(&mut SensorConfig)| {
        let mut s = Scenario::preset("paper-varying-current-noisy").unwrap();
        f(&mut s.sensors);
        s.validate().unwrap_err().to_string()
    };
    let e = bad(&|c| c.position.period = 0.015);
    assert!(
        e.contains("sensors.position.period") && e.contains("plant"),
        "{e}"
    );
    let e = bad(&|c| c.velocity.dropout = 1.5);
    assert!(e.contains("sensors.velocity.dropout"), "{e}");
    let e = bad(&|c| c.heading.sigma_deg = f64::NAN);
    assert!(e.contains("sensors.heading.sigma_deg"), "{e}");
    let e = bad(&|c| c.yaw_rate.latency = -0.1);
    assert!(e.contains("sensors.yaw_rate.latency"), "{e}");
    // Sensors that do not run need not fit the plant step, but must still be in range.
    let mut off = Scenario::preset("paper-varying-current").unwrap();
    off.sensors.position.period = 0.015;
    off.validate().unwrap();
    off.sensors.velocity.sigma = f64::NAN;
    let e = off.validate().unwrap_err().to_string();
    assert!(e.contains("sensors.velocity.sigma"), "{e}");
    // The noisy preset is scenario (ii) with the documented defaults, and it validates.
    let noisy = Scenario::preset("paper-varying-current-noisy").unwrap();
    noisy.validate().unwrap();
    assert_eq!(noisy.sensors, SensorConfig::realistic());
    let plain = Scenario::preset("paper-varying-current").unwrap();
    assert_eq!(
        Scenario {
            name: plain.name.clone(),
            description: plain.description.clone(),
            sensors: SensorConfig::default(),
            ..noisy
        },
        plain
    );
}

#[test]
fn perfect_channels_behind_the_navigation_filter_reproduce_ideal_sensors() {
    // σ = 0 everywhere: the filter's gain is 1, each fix is taken as it is, and the run is the ideal
    // one up to the rounding of p̂ = (z − d) + d.
    let (ideal, _) = run(None, 0, 60.0);
    let models = SensorModels {
        navigation: Navigation::Kalman,
        ..SensorModels::ideal(0.1)
    };
    let (filtered, _) = run(Some(models), 0, 60.0);
    assert_eq!(ideal.len(), filtered.len());
    for (a, b) in ideal.iter().zip(&filtered) {
        let m = b.measured.expect("a measurement at every guidance instant");
        assert!(
            (m.x - b.eta[0]).abs() < 1e-9 && (m.y - b.eta[1]).abs() < 1e-9,
            "t = {}",
            b.t
        );
        for i in 0..3 {
            assert!(
                (a.eta[i] - b.eta[i]).abs() < 1e-8,
                "t = {}: {:?} vs {:?}",
                a.t,
                a.eta,
                b.eta
            );
        }
    }
}

/// The documented realistic sensors, with the pose held and behind the navigation filters.
fn realistic_held_and_filtered() -> (SensorModels, SensorModels) {
    let realistic = SensorConfig::realistic().models();
    let kalman = SensorModels {
        navigation: Navigation::Kalman,
        ..realistic
    };
    (realistic, kalman)
}

/// RMS per axis of the position handed on minus the true one, over `t ≥ from`.
fn position_error_rms(samples: &[Sample], from: f64) -> f64 {
    let e: Vec<f64> = samples
        .iter()
        .filter(|s| s.t >= from)
        .filter_map(|s| {
            s.measured
                .map(|m| (m.x - s.eta[0]).powi(2) + (m.y - s.eta[1]).powi(2))
        })
        .collect();
    (e.iter().sum::<f64>() / (2.0 * e.len() as f64)).sqrt()
}

#[test]
fn the_navigation_filter_brings_the_position_error_to_the_riccati_prediction() {
    // The realistic sensors (1 Hz fixes, σ_p = 0.7 m, 0.1 s late, 2 % lost; DVL σ_v = 0.01 m/s at
    // 10 Hz, 0.05 s late, 2 % lost; heading σ_ψ = 0.2°) on scenario (ii), 370 s, six sensor seeds.
    let (realistic, kalman) = realistic_held_and_filtered();
    let from = 100.0;
    let seeds = 1..=6u64;
    let pooled = |m: SensorModels| {
        let ms: f64 = seeds
            .clone()
            .map(|seed| position_error_rms(&run(Some(m), seed, 370.0).0, from).powi(2))
            .sum();
        (ms / seeds.clone().count() as f64).sqrt()
    };
    let (e_hold, e_kf) = (pooled(realistic), pooled(kalman));
    // The prediction, derived independently of the filter's code: per axis the estimate's error is
    // a random walk of intensity q = (σ_v² + U² σ_ψ²)·T_v (U ≈ 1 m/s the vehicle's speed) observed
    // by a fix of variance R = σ_p² once a second, so the scalar Riccati recursion from P = R at
    // the first fix, P⁻ = P⁺ + q·1 s, P⁺ = P⁻R/(P⁻ + R), gives the error variance at every fix; its
    // mean over [from, 370 s] (between P⁺ and P⁻) is the expected mean squared error there.
    // The bounds: one run's error is correlated over ≈ √(R/q) ≈ 200 s, so 270 s of it is worth
    // about 1.5 independent samples per axis: six seeds × two axes give a χ² variable of ≈ 18
    // degrees of freedom, whose 0.1 % and 99.9 % quantiles are 0.33 and 2.3 times its mean: RMS
    // within [0.5, 1.6] × the prediction. (Over 30 seeds the filter gives 0.057 m against the
    // prediction's 0.056 m; without the compensation of the DVL's 0.05 s latency it gave 0.073 m, with
    // a wrong heading rotation metres; the zero-order hold gives σ_p itself.)
    let (r, q) = (
        0.7_f64.powi(2),
        (0.01_f64.powi(2) + 0.2_f64.to_radians().powi(2)) * 0.1,
    );
    let (mut p, mut sum, mut n) = (r, 0.0, 0);
    for k in 1..370 {
        let p_minus = p + q;
        p = p_minus * r / (p_minus + r);
        if k as f64 >= from {
            sum += (p + p_minus) / 2.0;
            n += 1;
        }
    }
    let predicted = (sum / n as f64).sqrt();
    println!(
        "RMS position error per axis over t >= {from} s, six seeds: hold {e_hold:.3} m, \
         filter {e_kf:.3} m, predicted {predicted:.3} m"
    );
    assert!(
        e_kf >= 0.5 * predicted && e_kf <= 1.6 * predicted,
        "filtered {e_kf} m vs predicted {predicted} m"
    );
    // The zero-order hold hands on the fix noise itself (σ_p per axis) plus the motion since it.
    assert!(e_hold >= 0.7, "hold {e_hold} m");
}

#[test]
fn the_navigation_filter_hands_on_a_heading_better_than_the_compass() {
    // Same runs: the heading handed on against the true one over t ≥ 100 s. The compass alone gives
    // its noise (σ_ψ = 0.2°) plus its age at the guidance instant (the newest reading is up to one
    // period old: 0.1 s × the yaw rate); the gyro-aided filter is claimed to halve at least the
    // compass's noise alone (its steady state is ≈ 0.014° with the gyro's 0.01 °/s; the rest is the
    // trapezoid between 10 Hz rate samples during manoeuvres).
    let (realistic, kalman) = realistic_held_and_filtered();
    let rms = |m: SensorModels| {
        let (mut ms, mut n) = (0.0, 0);
        for seed in 1..=6u64 {
            for s in run(Some(m), seed, 370.0).0.iter().filter(|s| s.t >= 100.0) {
                if let Some(mm) = s.measured {
                    ms += ssa(mm.psi - s.eta[2]).powi(2);
                    n += 1;
                }
            }
        }
        (ms / n as f64).sqrt().to_degrees()
    };
    let (held, filtered) = (rms(realistic), rms(kalman));
    println!("RMS heading error over t >= 100 s, six seeds: compass {held:.3} deg, filter {filtered:.3} deg");
    assert!(held >= 0.2, "compass {held} deg");
    assert!(filtered <= 0.5 * 0.2, "filter {filtered} deg");
}
