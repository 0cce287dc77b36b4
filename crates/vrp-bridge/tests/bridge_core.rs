//! The bridge core without a broker: messages as the vehicle publishes them in, references out.
//! References: the in-process guidance system fed the same measurements (the bus must not change the
//! guidance), hand computations of the heading reference and of the stale rule by the vehicle's clock.

use vrp_bridge::bridge::{guidance_system, Bridge, Outgoing};
use vrp_bridge::map::TopicMap;
use vrp_bridge::payload;
use vrp_bridge::vehicle::VehicleTopics;
use vrp_guidance::math::ssa;
use vrp_guidance::scenario::Scenario;
use vrp_guidance::system::Measurement;

fn scenario(law: &str) -> Scenario {
    let mut s = Scenario::preset("paper-constant-current").unwrap();
    s.guidance.law = law.into();
    s
}

fn setup(law: &str, stale: Option<f64>) -> (Bridge, VehicleTopics) {
    let map = TopicMap::load("blucy").unwrap();
    let datum = map.datum(None).unwrap();
    let scn = scenario(law);
    let bridge = Bridge::new(guidance_system(&scn, stale).unwrap(), map.clone(), datum);
    (bridge, VehicleTopics::new(map, datum))
}

fn value(msgs: &[Outgoing], topic: &str) -> Option<f64> {
    msgs.iter().find(|(t, _)| t == topic).map(|(_, p)| {
        payload::parse(p.as_bytes(), payload::StampUnit::Milliseconds)
            .unwrap()
            .value
    })
}

/// Feed one instant: the measurement's burst (if any) and the clock tick; return the bridge's answer.
fn instant(b: &mut Bridge, v: &VehicleTopics, t: f64, m: Option<&Measurement>) -> Vec<Outgoing> {
    let mut burst = m.map(|m| v.navigation(m)).unwrap_or_default();
    burst.push(v.clock(t));
    let mut tick = None;
    for (topic, p) in &burst {
        if let Some(now) = b.on_message(topic, p.as_bytes()) {
            tick = Some(now);
        }
    }
    b.tick(tick.expect("the clock ticked")).unwrap()
}

/// A pose on the paper's circle drifting outwards, with velocity: positions far from the datum origin
/// (tens of metres) and headings all round the compass.
fn pose(k: usize) -> Measurement {
    let t = k as f64 * 0.1;
    let a = 0.02 * t;
    let r = 25.0 + 0.01 * t;
    Measurement::pose(t, r * a.cos(), r * a.sin(), a + std::f64::consts::FRAC_PI_2)
        .with_ground_velocity(0.5, 0.02 * (0.3 * t).sin())
        .with_yaw_rate(0.017)
}

#[test]
fn over_the_bus_the_references_are_the_in_process_ones() {
    let (mut b, v) = setup("lnmpc", None);
    let mut reference = guidance_system(&scenario("lnmpc"), None).unwrap();
    for k in 0..300 {
        let m = pose(k);
        let msgs = instant(&mut b, &v, m.t, Some(&m));
        let want = reference.step(&m).unwrap().command;
        let (u, r) = (
            value(&msgs, "NGC/velocity/body/u/reference").unwrap(),
            value(&msgs, "NGC/velocity/body/r/reference").unwrap(),
        );
        // Only round-off of deg <-> rad and lat/lon <-> NED separates the two.
        assert!(
            (u - want.u_ref).abs() < 1e-6 && (r - want.r_ref).abs() < 1e-6,
            "k {k}: {u} {r} vs {want:?}"
        );
        let zeta = value(&msgs, "vrpg/guidance/zeta").unwrap();
        assert!((zeta - reference.zeta()).abs() < 1e-12);
    }
    assert_eq!(b.stats().accepted, 300);
}

#[test]
fn heading_reference_integrates_the_yaw_rate_reference_from_the_measured_heading() {
    let (mut b, v) = setup("lyapunov", None);
    let (mut h, mut rs) = (None::<f64>, Vec::new());
    for k in 0..50 {
        let m = pose(k);
        let msgs = instant(&mut b, &v, m.t, Some(&m));
        let r = value(&msgs, "NGC/velocity/body/r/reference").unwrap();
        let psi_r = value(&msgs, "NGC/pose/psi/reference").unwrap();
        // By hand: ψ_r(0) = measured ψ(0); ψ_r(k) = ψ_r(k-1) + r_r(k)·0.1.
        let want = match h {
            None => ssa(m.psi),
            Some(prev) => ssa(prev + r * 0.1),
        };
        assert!((psi_r - want).abs() < 1e-9, "k {k}: {psi_r} vs {want}");
        h = Some(want);
        rs.push(r);
    }
    assert!(rs.iter().any(|r| r.abs() > 1e-3), "the law turned");
}

#[test]
fn stale_by_the_vehicles_clock_gives_the_safe_command_and_the_next_fix_resumes() {
    let (mut b, v) = setup("lyapunov", Some(1.0));
    let mut last = Vec::new();
    for k in 0..20 {
        let m = pose(k);
        last = instant(&mut b, &v, m.t, Some(&m));
    }
    let held = value(&last, "NGC/velocity/body/r/reference").unwrap();
    assert!(held != 0.0);
    // Last fix at t = 1.9 s. Clock ticks without navigation: held until the age exceeds 1 s.
    let mut first_safe = None;
    for k in 20..40 {
        let t = k as f64 * 0.1;
        let msgs = instant(&mut b, &v, t, None);
        let safe = value(&msgs, "vrpg/guidance/safe_command").unwrap() == 1.0;
        let u = value(&msgs, "NGC/velocity/body/u/reference").unwrap();
        let r = value(&msgs, "NGC/velocity/body/r/reference").unwrap();
        if safe {
            first_safe.get_or_insert(t);
            assert_eq!((u, r), (0.0, 0.0));
        } else {
            assert_eq!(r, held, "t {t}: the last command is held");
        }
    }
    let first = first_safe.expect("the safe command came");
    assert!((first - 3.0).abs() < 1e-9, "first safe tick at {first}");
    let psi_r_held = value(&instant(&mut b, &v, 4.0, None), "NGC/pose/psi/reference").unwrap();
    assert!(
        value(&instant(&mut b, &v, 4.1, None), "NGC/pose/psi/reference").unwrap() == psi_r_held
    );
    // A fresh fix resumes guidance, the heading reference re-anchored on it.
    let m = pose(42);
    let msgs = instant(&mut b, &v, m.t, Some(&m));
    assert_eq!(value(&msgs, "vrpg/guidance/safe_command"), Some(0.0));
    assert!((value(&msgs, "NGC/pose/psi/reference").unwrap() - ssa(m.psi)).abs() < 1e-9);
}

#[test]
fn repeated_late_garbage_and_non_finite_messages_are_counted_by_the_systems_reasons() {
    let (mut b, v) = setup("lyapunov", None);
    let m0 = pose(0);
    let m1 = pose(1);
    instant(&mut b, &v, 0.0, Some(&m0));
    instant(&mut b, &v, 0.1, Some(&m1));
    // The same burst again: a duplicate stamp. The first burst again: a stamp from the past.
    instant(&mut b, &v, 0.1, Some(&m1));
    instant(&mut b, &v, 0.1, Some(&m0));
    assert_eq!(b.stats().rejected_duplicate, 1);
    assert_eq!(b.stats().rejected_backwards, 1);
    // Garbage is a payload error; a NaN heading reaches the system and is rejected by field.
    assert_eq!(b.on_message("ib_ins/heading", b"not a number"), None);
    assert_eq!(b.stats().payload_errors, 1);
    let m2 = pose(2);
    let burst = v.navigation(&m2);
    for (t, p) in &burst {
        let p = if t == "ib_ins/heading" {
            "NaN 200 1".to_string()
        } else {
            p.clone()
        };
        b.on_message(t, p.as_bytes());
    }
    b.tick(0.2).unwrap();
    assert_eq!(b.stats().rejected_invalid, 1);
    assert_eq!(
        b.take_rejection().map(|r| r.to_string()).as_deref(),
        Some("psi is not finite or out of range")
    );
    // A reading flagged not valid is ignored; an unknown topic is counted.
    b.on_message("ib_ins/heading", b"10 300 0");
    b.on_message("some/other/topic", b"1 300 1");
    assert_eq!((b.stats().flagged_invalid, b.stats().unknown_topic), (1, 1));
    assert_eq!(b.stats().accepted, 2);
}

#[test]
fn a_latitude_step_is_a_north_step_of_the_meridian_radius() {
    // Independent of map_3d: M = a(1 − e²)/(1 − e² sin² φ)^{3/2} at the blucy datum.
    let (mut b, v) = setup("lyapunov", None);
    let (lat0, lon0) = (44.395762f64, 8.931207f64);
    let (a, f) = (6378137.0f64, 1.0 / 298.257223563);
    let e2 = f * (2.0 - f);
    let m_rad = a * (1.0 - e2) / (1.0 - e2 * lat0.to_radians().sin().powi(2)).powf(1.5);
    let dlat: f64 = 2e-4;
    let north = m_rad * dlat.to_radians();
    for (topic, p) in [
        ("ib_ins/navigation/latitude", format!("{} 0 1", lat0 + dlat)),
        ("ib_ins/navigation/longitude", format!("{lon0} 0 1")),
        ("ib_ins/heading", "90 0 1".to_string()),
    ] {
        b.on_message(topic, p.as_bytes());
    }
    b.tick(0.0).unwrap();
    let r = b.system().report();
    // The VRP errors are those of the pose (north, 0, ψ = π/2): compare with an in-process system.
    let mut g = guidance_system(&scenario("lyapunov"), None).unwrap();
    let want = g
        .step(&Measurement::pose(
            0.0,
            north,
            0.0,
            std::f64::consts::FRAC_PI_2,
        ))
        .unwrap()
        .report;
    assert!(
        (r.errors.x_e - want.errors.x_e).abs() < 2e-3
            && (r.errors.y_e - want.errors.y_e).abs() < 2e-3,
        "{:?} vs {:?}",
        r.errors,
        want.errors
    );
    let _ = v;
}
