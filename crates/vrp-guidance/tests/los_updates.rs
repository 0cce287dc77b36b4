//! ILOS and ALOS step by step against an independent Python iteration of the published update laws
//! (`scripts/reference/los_updates.py`, MSS `ILOSpsi.m` / `ALOSpsi.m`, Fossen & Aguiar 2024 projection):
//! 1000 steps of a recorded cross-track error sequence, output ψ_d and state (y_int, β̂) to 1e-12.

use serde_json::Value;
use vrp_guidance::guidance::los::{AlosCore, IlosCore};

fn floats(v: &Value) -> Vec<f64> {
    v.as_array()
        .expect("array")
        .iter()
        .map(|x| x.as_f64().expect("number"))
        .collect()
}

#[test]
fn ilos_and_alos_match_the_reference_iteration_to_1e_12() {
    let fx: Value = serde_json::from_str(include_str!("fixtures/los_updates.json")).unwrap();
    let h = fx["h"].as_f64().unwrap();
    let ye = floats(&fx["y_e"]);
    let pih = floats(&fx["pi_h"]);
    assert_eq!(ye.len(), 1000);
    let cases = fx["cases"].as_array().unwrap();
    assert_eq!(cases.len(), 4);
    let mut crossed_wrap = false;
    for c in cases {
        let psi_ref = floats(&c["psi_d"]);
        let state_ref = floats(&c["state"]);
        let delta = c["delta"].as_f64().unwrap();
        let mut ilos = IlosCore {
            delta,
            kappa: c["kappa"].as_f64().unwrap_or(0.0),
            y_int: 0.0,
        };
        let mut alos = AlosCore {
            delta,
            gamma: c["gamma"].as_f64().unwrap_or(0.0),
            beta_max: c["beta_max"].as_f64().unwrap_or(1.0),
            beta_hat: 0.0,
        };
        let law = c["law"].as_str().unwrap();
        for k in 0..ye.len() {
            let (out, state) = match law {
                "ilos" => (ilos.step(pih[k], ye[k], h), ilos.y_int),
                "alos" => (alos.step(pih[k], ye[k], h), alos.beta_hat),
                other => panic!("unknown law {other}"),
            };
            assert!(
                (out - psi_ref[k]).abs() <= 1e-12,
                "{law} Δ={delta} step {k}: ψ_d {out} vs {}",
                psi_ref[k]
            );
            assert!(
                (state - state_ref[k]).abs() <= 1e-12,
                "{law} Δ={delta} step {k}: state {state} vs {}",
                state_ref[k]
            );
            if k > 0 && (psi_ref[k] - psi_ref[k - 1]).abs() > 6.0 {
                crossed_wrap = true;
            }
        }
    }
    assert!(crossed_wrap, "the fixture must exercise the ±π wrap of ψ_d");
}
