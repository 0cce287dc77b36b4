//! Your own loop: your plant, your sensors, your inner loop — and the crate's guidance system
//! turning noisy, slow measurements into references.
//!
//! Run it with `cargo run --release -p vrp-guidance --example own_loop`; `cargo test` runs the test
//! at the bottom (the vehicle must reach the paper's circle and stay on it).
//!
//! The plant is *not* the crate's `Plant`: a few lines of a surge/yaw model with linear damping
//! (`m u̇ = τ_X − d_u u`, `I ṙ = τ_N − d_r r`, no sway relative to the water) drifting in a 0.2 m/s
//! current. The sensors are a 1 Hz position fix (σ = 0.5 m), a 10 Hz heading (σ = 0.3°) and a
//! 10 Hz DVL ground velocity (σ = 0.01 m/s) that loses 5 % of its pings. The inner loop is a
//! proportional speed / yaw-rate loop with feed-forward of the damping. The guidance system is the
//! paper's (LNMPC, Eq. 39, with the AEKF sideslip observer, Eq. 25) built from the
//! `paper-varying-current` preset, i.e. the circle of radius 30 m about the origin at U_d = 0.5 m/s.
//!
//! Between the sensors and the guidance system sits, optionally, the crate's navigation filter
//! ([`PositionFilter`]: dead reckoning on the DVL between fixes, each fix blended in; docs/sensors.md,
//! "Navigation filter"). `main` runs the loop both ways and prints what the filter changes.

use vrp_guidance::math::{body_to_ned, Rng};
use vrp_guidance::navigation::{PositionFilter, PositionFilterParams};
use vrp_guidance::scenario::Scenario;
use vrp_guidance::system::Measurement;

/// The user's vehicle: pose (x, y, ψ) in NED and surge speed / yaw rate relative to the water.
struct MyBoat {
    x: f64,
    y: f64,
    psi: f64,
    u: f64,
    r: f64,
}

impl MyBoat {
    const MASS: f64 = 30.0; // kg (with added mass)
    const INERTIA: f64 = 3.0; // kg m^2
    const D_U: f64 = 20.0; // N s/m
    const D_R: f64 = 5.0; // N m s
    const CURRENT: [f64; 2] = [0.0, 0.2]; // m/s North, East (flowing toward East)

    /// Euler step of `h` seconds under surge force `tx` (N) and yaw torque `tn` (N m).
    fn step(&mut self, tx: f64, tn: f64, h: f64) {
        let (s, c) = self.psi.sin_cos();
        self.x += h * (self.u * c + Self::CURRENT[0]);
        self.y += h * (self.u * s + Self::CURRENT[1]);
        self.psi += h * self.r;
        self.u += h * (tx - Self::D_U * self.u) / Self::MASS;
        self.r += h * (tn - Self::D_R * self.r) / Self::INERTIA;
    }

    /// Velocity over ground in body axes (what a DVL in bottom track measures).
    fn ground_velocity(&self) -> [f64; 2] {
        let (s, c) = self.psi.sin_cos();
        let [n, e] = Self::CURRENT;
        [self.u + c * n + s * e, -s * n + c * e]
    }
}

/// What one run of the loop gives, one entry per guidance step.
struct Run {
    /// Distance of the true position from the circle (m).
    distance: Vec<f64>,
    /// Surge-speed reference (m/s).
    u_ref: Vec<f64>,
}

/// Runs `seconds` of the loop, the position fixes handed on as they are (held between fixes) or,
/// with `filtered`, through the navigation filter.
fn run(seconds: f64, filtered: bool) -> Run {
    let scenario = Scenario::preset("paper-varying-current").expect("preset");
    let mut guidance = scenario.build_guidance_system().expect("valid scenario");
    let mut boat = MyBoat {
        x: 20.0,
        y: 0.0,
        psi: 0.0,
        u: 0.0,
        r: 0.0,
    };
    let mut rng = Rng::new(42);
    let (dt, h) = (0.1, 0.01); // guidance period, plant step (s)
                               // The filter's noise model is the sensors' (below); it keeps 4 past times for late fixes.
    let mut nav = PositionFilter::new(
        PositionFilterParams {
            fix_sigma: 0.5,
            velocity_sigma: 0.01,
            heading_sigma: 0.3_f64.to_radians(),
            velocity_period: 0.1,
        },
        4,
    )
    .expect("valid filter parameters");
    let mut fix = [boat.x, boat.y];
    let mut v_ned = [0.0; 2];
    let mut out_run = Run {
        distance: Vec::new(),
        u_ref: Vec::new(),
    };
    for k in 0..(seconds / dt).round() as usize {
        let t = k as f64 * dt;
        // Sensors: a new position fix once a second, held in between.
        let new_fix = k % 10 == 0;
        if new_fix {
            fix = [boat.x + 0.5 * rng.normal(), boat.y + 0.5 * rng.normal()];
        }
        let psi = boat.psi + 0.3_f64.to_radians() * rng.normal();
        let [u, v] = boat.ground_velocity();
        let dvl =
            (rng.uniform() > 0.05).then(|| [u + 0.01 * rng.normal(), v + 0.01 * rng.normal()]);
        // Navigation: dead-reckon on the DVL (the last ping again when one is lost), then blend
        // in the fix; or hand the held fix on.
        let position = if filtered {
            if let Some(g) = dvl {
                v_ned = body_to_ned(psi, g);
            }
            nav.propagate(t, v_ned).expect("finite velocity");
            if new_fix {
                nav.correct(t, fix).expect("finite fix");
            }
            nav.estimate().expect("a fix at t = 0")
        } else {
            fix
        };
        let mut m = Measurement::pose(t, position[0], position[1], psi).with_yaw_rate(boat.r);
        if let Some([u, v]) = dvl {
            m = m.with_ground_velocity(u, v);
        }
        // Guidance: measurements in, references out (a lost DVL ping is simply left out).
        let out = guidance.step(&m).expect("no component failure");
        let (u_ref, r_ref) = (out.command.u_ref, out.command.r_ref);
        // The user's inner loop: damping feed-forward + proportional feedback, 100 Hz.
        for _ in 0..10 {
            let tx = MyBoat::D_U * u_ref + 40.0 * (u_ref - boat.u);
            let tn = MyBoat::D_R * r_ref + 20.0 * (r_ref - boat.r);
            boat.step(tx.clamp(-40.0, 40.0), tn.clamp(-5.0, 5.0), h);
        }
        out_run.distance.push((boat.x.hypot(boat.y) - 30.0).abs());
        out_run.u_ref.push(u_ref);
    }
    out_run
}

/// Mean and largest distance from the circle, and RMS step-to-step change of u_ref, over the last
/// 60 s.
fn last_minute(r: &Run) -> (f64, f64, f64) {
    let d = &r.distance[r.distance.len() - 600..];
    let u = &r.u_ref[r.u_ref.len() - 601..];
    let mean = d.iter().sum::<f64>() / d.len() as f64;
    let max = d.iter().cloned().fold(0.0, f64::max);
    let du = (u.windows(2).map(|w| (w[1] - w[0]).powi(2)).sum::<f64>() / 600.0).sqrt();
    (mean, max, du)
}

fn main() {
    for (name, filtered) in [("fixes held", false), ("navigation filter", true)] {
        let r = run(300.0, filtered);
        let (mean, max, du) = last_minute(&r);
        println!(
            "{name}: distance from the circle over the last 60 s: mean {mean:.2} m, max {max:.2} m \
             (start: {:.1} m); RMS step change of u_ref {du:.4} m/s",
            r.distance[0]
        );
    }
}

#[test]
fn reaches_the_path_and_stays_on_it() {
    let mut du = [0.0; 2];
    for filtered in [false, true] {
        let r = run(200.0, filtered);
        assert!(r.distance[0] > 9.0, "starts 10 m inside the circle");
        let (mean, max, d) = last_minute(&r);
        assert!(
            mean < 0.5 && max < 1.5,
            "filtered {filtered}, last 60 s: mean {mean} m, max {max} m"
        );
        du[filtered as usize] = d;
    }
    // Held fixes jump by ≈ √2·σ_p = 0.7 m once a second; through the filter the estimate moves by
    // the gain times the innovation, K ≈ √(q/R) ≈ 0.01 per fix here (q = σ_v²·T_v per second,
    // R = σ_p²), so the position input's jumps, and the commands they cause, are ~ 100× smaller:
    // at least 10× is required.
    assert!(
        du[1] < du[0] / 10.0,
        "RMS du_ref: held {} vs filtered {}",
        du[0],
        du[1]
    );
}
