//! Every registered guidance law builds from the defaults, and bad baseline settings are rejected
//! with the offending field named.

use vrp_guidance::scenario::{Scenario, GUIDANCE_LAWS};
use vrp_guidance::ConfigError;

#[test]
fn every_registered_law_builds_and_reports_its_name() {
    for (name, _) in GUIDANCE_LAWS {
        let mut s = Scenario::preset("paper-constant-current").unwrap();
        s.guidance.law = (*name).into();
        let g = s.build_guidance().unwrap();
        assert_eq!(g.name(), *name);
    }
    for name in ["vrp-pi", "ao-los", "plos", "ilos", "alos"] {
        assert!(
            GUIDANCE_LAWS.iter().any(|(n, _)| *n == name),
            "{name} not registered"
        );
    }
}

fn field_of(e: ConfigError) -> String {
    match e {
        ConfigError::OutOfRange { field, .. }
        | ConfigError::Invalid { field, .. }
        | ConfigError::UnknownName { field, .. } => field,
    }
}

/// (law, edit that breaks one setting, the field the error must name)
type Case = (&'static str, Box<dyn Fn(&mut Scenario)>, &'static str);

#[test]
fn bad_settings_name_the_field() {
    let base = Scenario::preset("paper-varying-current").unwrap();
    let cases: Vec<Case> = vec![
        (
            "vrp-pi",
            Box::new(|s| s.guidance.vrp_pi.i_ye = -0.1),
            "guidance.vrp_pi.i_ye",
        ),
        (
            "ilos",
            Box::new(|s| s.guidance.ilos.delta = 0.0),
            "guidance.ilos.delta",
        ),
        (
            "ilos",
            Box::new(|s| s.guidance.ilos.kappa = f64::NAN),
            "guidance.ilos.kappa",
        ),
        (
            "alos",
            Box::new(|s| s.guidance.alos.beta_max_deg = 95.0),
            "guidance.alos.beta_max_deg",
        ),
        (
            "alos",
            Box::new(|s| s.guidance.alos.gamma = 0.0),
            "guidance.alos.gamma",
        ),
        (
            "plos",
            Box::new(|s| s.guidance.plos.heading.k_psi = -1.0),
            "guidance.plos.heading.k_psi",
        ),
        (
            "plos",
            Box::new(|s| s.guidance.plos.projector.samples = 1),
            "guidance.plos.projector.samples",
        ),
        (
            "ao-los",
            Box::new(|s| s.guidance.ao_los.observer.rho_x = 0.0),
            "guidance.ao_los.observer.rho_x",
        ),
        (
            "ao-los",
            Box::new(|s| s.guidance.ao_los.speed.k_xe = -2.0),
            "guidance.ao_los.speed.k_xe",
        ),
    ];
    for (law, edit, field) in cases {
        let mut s = base.clone();
        s.guidance.law = law.into();
        edit(&mut s);
        let e = s
            .build_guidance()
            .err()
            .unwrap_or_else(|| panic!("{field} accepted"));
        assert_eq!(field_of(e), field);
    }
}
