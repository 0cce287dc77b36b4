//! The paper's simulation study (Sect. 6) as data: which controllers, which scenarios, which sweeps.
//!
//! A study is a list of [`ControllerSpec`]s (label, guidance law, observer, inner loop, colour, optional
//! TOML overrides) applied to the two scenario presets through the [`Scenario`] fields `guidance.law`,
//! `observer.kind` and `inner_loop.kind`, and expanded into [`Job`]s:
//!
//! - **scenario** runs: (i) constant and (ii) time-varying current (presets `paper-constant-current`,
//!   `paper-varying-current`, V_c = 0.3 m/s), every controller, 370 s;
//! - **sweep** runs: V_c = 0, 0.05, …, 0.5 m/s (the paper does not give the step; 0.05 m/s, `docs/design/modelling.md` §5), both current
//!   types, the controllers whose [`Role`] is in the paper's comparison (VRP-PI, LNMPC, AO-LOS); the point
//!   equal to the preset's speed *is* the scenario run and is not simulated twice;
//! - **Monte Carlo** runs: the scenario runs with the *plant's* inertia and damping scaled by
//!   `1 + δ_m`, `1 + δ_d`, drawn uniformly in `[−spread, spread]` (default ±20 %) from a seeded generator;
//!   draw *i* is the same for every controller and both currents (common random numbers), so the
//!   controllers are compared on identical plants. The controllers' nominal model stays unperturbed.
//!
//! Every job is a pure function of the study settings, so the results do not depend on `--jobs` or on
//! the order in which jobs finish.

use crate::error::Result;
use crate::{bail, invalid};
use serde::Serialize;
use vrp_guidance::math::Rng;
use vrp_guidance::metrics::MetricsSettings;
use vrp_guidance::scenario::{Scenario, GUIDANCE_LAWS, GUIDANCE_REGISTRY, INNER_LOOPS, OBSERVERS};

/// What part a controller plays in the paper's comparison (the verdicts look controllers up by role).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Role {
    /// The VRP-PI baseline.
    Pi,
    /// The proposed LNMPC (+ AEKF), the smooth formulation (`docs/solver.md`).
    Lnmpc,
    /// The paper's exact LNMPC, Eq. (39) (+ AEKF), beside ours: scenario runs and sweeps, no
    /// Monte Carlo, no verdict.
    LnmpcPaper,
    /// The AO-LOS baseline.
    AoLos,
    /// Any other controller (the extra LOS laws): in the scenario runs, not in the sweeps or verdicts.
    Extra,
}

impl Role {
    /// Whether controllers of this role run in the robustness sweeps.
    pub fn in_sweeps(self) -> bool {
        self != Role::Extra
    }

    /// Whether controllers of this role run in the Monte Carlo study (the verdicts' three).
    pub fn in_monte_carlo(self) -> bool {
        matches!(self, Role::Pi | Role::Lnmpc | Role::AoLos)
    }

    /// The role in words, for tables.
    pub fn describe(self) -> &'static str {
        match self {
            Role::Pi => "baseline of the paper (VRP-PI)",
            Role::Lnmpc => "method of the paper (LNMPC, smooth formulation)",
            Role::LnmpcPaper => {
                "method of the paper, Eq. (39) exactly (scenario runs and sweeps, no verdict)"
            }
            Role::AoLos => "baseline of the paper (AO-LOS)",
            Role::Extra => "extra (scenario runs only, no verdict)",
        }
    }
}

/// One controller configuration of the study.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ControllerSpec {
    /// Label in figures and tables.
    pub label: String,
    /// File-name-safe key (lower case, `-`).
    pub key: String,
    /// Role in the comparison.
    pub role: Role,
    /// `guidance.law`.
    pub law: String,
    /// `observer.kind`.
    pub observer: String,
    /// `inner_loop.kind`.
    pub inner_loop: String,
    /// Line colour (sRGB), the same in every figure.
    pub colour: [u8; 3],
    /// TOML merged into the scenario after the three names are set (e.g. gains), or empty.
    pub overrides: String,
}

impl ControllerSpec {
    fn new(
        label: &str,
        key: &str,
        role: Role,
        (law, observer, inner): (&str, &str, &str),
        colour: [u8; 3],
    ) -> Self {
        Self {
            label: label.into(),
            key: key.into(),
            role,
            law: law.into(),
            observer: observer.into(),
            inner_loop: inner.into(),
            colour,
            overrides: String::new(),
        }
    }

    /// `base` with this controller's law, observer, inner loop and overrides (not validated).
    pub fn apply(&self, base: &Scenario) -> Result<Scenario> {
        let mut s = base.clone();
        s.guidance.law = self.law.clone();
        s.observer.kind = self.observer.clone();
        s.inner_loop.kind = self.inner_loop.clone();
        if self.overrides.trim().is_empty() {
            return Ok(s);
        }
        let patch: toml::Table = toml::from_str(&self.overrides)
            .map_err(|e| invalid!("controller '{}': overrides: {}", self.label, e.message()))?;
        let mut v = toml::Value::try_from(&s).map_err(|e| invalid!("{e}"))?;
        merge(&mut v, toml::Value::Table(patch));
        v.try_into().map_err(|e: toml::de::Error| {
            invalid!("controller '{}': overrides: {}", self.label, e.message())
        })
    }
}

/// Deep-merge `patch` into `base` (tables merged key by key, anything else replaced).
fn merge(base: &mut toml::Value, patch: toml::Value) {
    match (base, patch) {
        (toml::Value::Table(b), toml::Value::Table(p)) => {
            for (k, v) in p {
                match b.get_mut(&k) {
                    Some(slot) => merge(slot, v),
                    None => {
                        b.insert(k, v);
                    }
                }
            }
        }
        (b, p) => *b = p,
    }
}

/// Okabe–Ito colour-blind-safe palette (Okabe & Ito 2008), one colour per controller throughout.
pub mod colours {
    /// Vermillion.
    pub const VERMILLION: [u8; 3] = [213, 94, 0];
    /// Blue.
    pub const BLUE: [u8; 3] = [0, 114, 178];
    /// Bluish green.
    pub const GREEN: [u8; 3] = [0, 158, 115];
    /// Orange.
    pub const ORANGE: [u8; 3] = [230, 159, 0];
    /// Reddish purple.
    pub const PURPLE: [u8; 3] = [204, 121, 167];
    /// Sky blue.
    pub const SKY: [u8; 3] = [86, 180, 233];
    /// Yellow, darkened from Okabe–Ito's (240, 228, 66) to stay visible on white.
    pub const YELLOW: [u8; 3] = [190, 170, 0];
}

/// The paper's controllers (Sect. 6): VRP-PI, LNMPC + AEKF, AO-LOS, all with the NASMC inner loop;
/// with `with_los`, also every other law of the guidance registry
/// ([`GUIDANCE_REGISTRY`]) but the auxiliary law (43), which
/// is the LNMPC's CLF reference and fallback rather than a controller of the paper's study: today
/// Fossen's PLOS, ILOS and ALOS. Labels and keys come from the registry, so a law added there is
/// in this list without an edit here.
pub fn paper_set(with_los: bool) -> Vec<ControllerSpec> {
    use colours::*;
    let spec = |law: &str, role: Role, observer: &str, colour: [u8; 3]| {
        let label = GUIDANCE_REGISTRY
            .iter()
            .find(|c| c.name == law)
            .map_or(law, |c| c.label);
        ControllerSpec::new(label, law, role, (law, observer, "nasmc"), colour)
    };
    // The paper's comparison (Sect. 6.1): the laws the verdicts read, by role; and the paper's exact
    // LNMPC beside the default (smooth) one, drawn first so that ours lies on top of it.
    let mut paper_lnmpc = ControllerSpec::new(
        "LNMPC (paper)",
        "lnmpc-paper",
        Role::LnmpcPaper,
        ("lnmpc", "aekf", "nasmc"),
        SKY,
    );
    paper_lnmpc.overrides = "[guidance.lnmpc]\nformulation = \"paper\"\n".into();
    let mut v = vec![
        spec("vrp-pi", Role::Pi, "none", VERMILLION),
        paper_lnmpc,
        spec("lnmpc", Role::Lnmpc, "aekf", BLUE),
        spec("ao-los", Role::AoLos, "none", GREEN),
    ];
    if with_los {
        const EXTRA: [[u8; 3]; 3] = [ORANGE, PURPLE, YELLOW];
        let extra = GUIDANCE_REGISTRY
            .iter()
            .filter(|c| c.name != "lyapunov" && !v.iter().any(|s| s.law == c.name))
            .map(|c| c.name)
            .collect::<Vec<_>>();
        for (i, law) in extra.into_iter().enumerate() {
            v.push(spec(law, Role::Extra, "none", EXTRA[i % EXTRA.len()]));
        }
    }
    v
}

/// A small test set built from the simplest components (the auxiliary Lyapunov law (43) with two gain
/// pairs, the PI inner loop, no observer): fast, for checking the study machinery. Its verdicts say
/// nothing about the paper; the report says so.
pub fn dev_set() -> Vec<ControllerSpec> {
    use colours::*;
    let mut soft = ControllerSpec::new(
        "Lyapunov k=0.3/0.4 (stand-in)",
        "dev-lyap-soft",
        Role::Lnmpc,
        ("lyapunov", "none", "pi"),
        BLUE,
    );
    soft.overrides = "[guidance.lyapunov]\nk1 = 0.3\nk2 = 0.4\n".into();
    vec![
        ControllerSpec::new(
            "Lyapunov k=0.8/1 (stand-in)",
            "dev-lyap",
            Role::Pi,
            ("lyapunov", "none", "pi"),
            VERMILLION,
        ),
        soft,
    ]
}

/// The two current types of the study.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum CurrentKind {
    /// Scenario (i): constant current.
    Constant,
    /// Scenario (ii): direction Eq. (78).
    Varying,
}

impl CurrentKind {
    /// Both, in report order.
    pub const ALL: [CurrentKind; 2] = [CurrentKind::Constant, CurrentKind::Varying];

    /// The scenario preset.
    pub fn preset(self) -> &'static str {
        match self {
            CurrentKind::Constant => "paper-constant-current",
            CurrentKind::Varying => "paper-varying-current",
        }
    }

    /// Short key for file names.
    pub fn key(self) -> &'static str {
        match self {
            CurrentKind::Constant => "constant",
            CurrentKind::Varying => "varying",
        }
    }

    /// Words for captions.
    pub fn words(self) -> &'static str {
        match self {
            CurrentKind::Constant => "constant current",
            CurrentKind::Varying => "time-varying current",
        }
    }
}

/// Which part of the study a job belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Group {
    /// Scenario (i)/(ii) at the preset's current.
    Scenario,
    /// Robustness sweep over V_c.
    Sweep,
    /// Model-uncertainty Monte Carlo.
    MonteCarlo,
}

impl Group {
    /// Folder name under `runs/`.
    pub fn key(self) -> &'static str {
        match self {
            Group::Scenario => "scenario",
            Group::Sweep => "sweep",
            Group::MonteCarlo => "monte-carlo",
        }
    }
}

/// Settings of a study.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StudySettings {
    /// Simulated duration of every run (s). Default 370 (paper §6.1).
    pub duration: f64,
    /// Current speeds of the robustness sweep (m/s). Default 0, 0.05, …, 0.5.
    pub sweep_speeds: Vec<f64>,
    /// Monte Carlo draws per current type. Default 10.
    pub mc_count: usize,
    /// Seed of the Monte Carlo draws and of every scenario's `seed`. Default 1.
    pub seed: u64,
    /// Half-width of the uniform plant inertia perturbation (fraction). Default 0.2.
    pub mc_mass_spread: f64,
    /// Half-width of the uniform plant damping perturbation (fraction). Default 0.2.
    pub mc_damping_spread: f64,
    /// Index settings (normalisation 5 m, steady-state window 100 s).
    pub metrics: MetricsSettings,
    /// Sweep and Monte Carlo CSVs keep every this-many-th guidance sample (scenario CSVs keep all;
    /// metrics always use all). Default 10 (1 s).
    pub sweep_csv_every: usize,
    /// Whether this is the reduced `--quick` study.
    pub quick: bool,
}

impl StudySettings {
    /// The paper's study.
    pub fn full() -> Self {
        Self {
            duration: 370.0,
            sweep_speeds: (0..=10).map(|i| i as f64 * 0.05).map(round_speed).collect(),
            mc_count: 10,
            seed: 1,
            mc_mass_spread: 0.2,
            mc_damping_spread: 0.2,
            metrics: MetricsSettings::default(),
            sweep_csv_every: 10,
            quick: false,
        }
    }

    /// A quick look (and the tests' study): 60 s runs with the steady state taken over their last
    /// 30 s (the full study's 100 s window would be the whole run, transient included), 3 sweep
    /// points, 2 Monte Carlo draws.
    pub fn quick() -> Self {
        let full = Self::full();
        Self {
            duration: 60.0,
            sweep_speeds: vec![0.0, 0.25, 0.5],
            mc_count: 2,
            quick: true,
            metrics: MetricsSettings {
                steady_window: 30.0,
                ..full.metrics
            },
            ..full
        }
    }

    /// Field-level checks.
    pub fn validate(&self) -> Result<()> {
        if !(self.duration > 0.0 && self.duration.is_finite()) {
            bail!("duration = {} must be a finite number > 0 s", self.duration);
        }
        if self.sweep_speeds.is_empty() {
            bail!("the sweep needs at least one current speed");
        }
        for &v in &self.sweep_speeds {
            if !(0.0..=10.0).contains(&v) {
                bail!("sweep speed {v} m/s is out of range [0, 10]");
            }
        }
        for (name, v) in [
            ("mc mass spread", self.mc_mass_spread),
            ("mc damping spread", self.mc_damping_spread),
        ] {
            if !(0.0..=0.9).contains(&v) {
                bail!("{name} = {v} is out of range [0, 0.9]");
            }
        }
        if self.sweep_csv_every == 0 {
            bail!("sweep_csv_every must be >= 1");
        }
        self.metrics.validate().map_err(|e| invalid!("{e}"))
    }

    /// The Monte Carlo draws `(δ_m, δ_d)`, uniform in ±spread, from `seed` (draw i is the same for every
    /// controller and current type).
    pub fn mc_draws(&self) -> Vec<(f64, f64)> {
        let mut rng = Rng::new(self.seed);
        (0..self.mc_count)
            .map(|_| {
                let m = rng.uniform_in(-self.mc_mass_spread, self.mc_mass_spread);
                let d = rng.uniform_in(-self.mc_damping_spread, self.mc_damping_spread);
                (m, d)
            })
            .collect()
    }
}

/// Speeds are kept to 1e-9 m/s so that 0.05·6 prints as 0.3 and matches the preset.
fn round_speed(v: f64) -> f64 {
    (v * 1e9).round() / 1e9
}

/// One simulation of the study.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Job {
    /// Position in the study (the order of every table).
    pub index: usize,
    /// Unique, file-name-safe id, e.g. `sweep/constant_vc0.25_lnmpc`.
    pub id: String,
    /// Part of the study.
    pub group: Group,
    /// Current type.
    pub current: CurrentKind,
    /// Index into the controller list.
    pub controller: usize,
    /// Current speed (m/s).
    pub vc: f64,
    /// Monte Carlo draw index, if any.
    pub mc_index: Option<usize>,
    /// Plant inertia perturbation (fraction).
    pub mass_perturbation: f64,
    /// Plant damping perturbation (fraction).
    pub damping_perturbation: f64,
    /// The fully resolved scenario.
    #[serde(skip)]
    pub scenario: Scenario,
}

/// The preset speed of a current type (0.3 m/s for both).
fn preset_speed(s: &Scenario) -> f64 {
    use vrp_guidance::scenario::CurrentConfig as C;
    match &s.current {
        C::None => 0.0,
        C::Constant { speed, .. } | C::Sinusoidal { speed, .. } | C::GaussMarkov { speed, .. } => {
            *speed
        }
    }
}

/// A study: settings, controllers and the jobs they expand to.
#[derive(Debug, Clone)]
pub struct Study {
    /// Settings.
    pub settings: StudySettings,
    /// Controllers.
    pub controllers: Vec<ControllerSpec>,
    /// Every run, in table order.
    pub jobs: Vec<Job>,
}

impl Study {
    /// Expand settings × controllers into jobs, validating every controller on both presets first: a
    /// controller whose law, observer or inner loop is not built into this binary is an error naming it
    /// (never silently skipped).
    pub fn new(settings: StudySettings, controllers: Vec<ControllerSpec>) -> Result<Self> {
        if controllers.is_empty() {
            bail!("the controller list is empty");
        }
        let mut problems = Vec::new();
        for (i, c) in controllers.iter().enumerate() {
            if controllers[..i].iter().any(|d| d.key == c.key) {
                bail!("two controllers share the key '{}'", c.key);
            }
            for kind in CurrentKind::ALL {
                let base = Scenario::preset(kind.preset()).map_err(|e| invalid!("{e}"))?;
                match c
                    .apply(&base)
                    .and_then(|s| s.validate().map_err(|e| invalid!("{e}")))
                {
                    Ok(()) => {}
                    Err(e) => {
                        problems.push(format!(
                            "controller '{}' (guidance.law = {}, observer.kind = {}, inner_loop.kind = {}): {e}",
                            c.label, c.law, c.observer, c.inner_loop
                        ));
                        break;
                    }
                }
            }
        }
        if !problems.is_empty() {
            bail!(
                "{} of {} configured controllers cannot be built by this binary:\n  {}\n\
                 (built in: guidance laws [{}], observers [{}], inner loops [{}])",
                problems.len(),
                controllers.len(),
                problems.join("\n  "),
                names(GUIDANCE_LAWS),
                names(OBSERVERS),
                names(INNER_LOOPS)
            );
        }
        settings.validate()?;
        let mut jobs = Vec::new();
        let mut push = |group: Group,
                        kind: CurrentKind,
                        ci: usize,
                        vc: Option<f64>,
                        mc: Option<(usize, f64, f64)>|
         -> Result<()> {
            let c = &controllers[ci];
            let mut base = Scenario::preset(kind.preset()).map_err(|e| invalid!("{e}"))?;
            base.duration = settings.duration;
            base.seed = settings.seed;
            if let Some(v) = vc {
                base.current = base.current.with_speed(v);
            }
            if let Some((_, m, d)) = mc {
                base.vehicle.mass_perturbation = m;
                base.vehicle.damping_perturbation = d;
            }
            let speed = preset_speed(&base);
            let id = match group {
                Group::Scenario => format!("{}_{}", kind.key(), c.key),
                Group::Sweep => format!("{}_vc{:.2}_{}", kind.key(), speed, c.key),
                Group::MonteCarlo => {
                    format!(
                        "{}_mc{:03}_{}",
                        kind.key(),
                        mc.map(|x| x.0).unwrap_or(0),
                        c.key
                    )
                }
            };
            let mut scn = c.apply(&base)?;
            scn.name = format!("{}/{}", group.key(), id);
            jobs.push(Job {
                index: jobs.len(),
                id: format!("{}/{}", group.key(), id),
                group,
                current: kind,
                controller: ci,
                vc: speed,
                mc_index: mc.map(|x| x.0),
                mass_perturbation: mc.map(|x| x.1).unwrap_or(0.0),
                damping_perturbation: mc.map(|x| x.2).unwrap_or(0.0),
                scenario: scn,
            });
            Ok(())
        };
        for kind in CurrentKind::ALL {
            for ci in 0..controllers.len() {
                push(Group::Scenario, kind, ci, None, None)?;
            }
        }
        let swept: Vec<usize> = (0..controllers.len())
            .filter(|&i| controllers[i].role.in_sweeps())
            .collect();
        let drawn: Vec<usize> = (0..controllers.len())
            .filter(|&i| controllers[i].role.in_monte_carlo())
            .collect();
        for kind in CurrentKind::ALL {
            let preset =
                preset_speed(&Scenario::preset(kind.preset()).map_err(|e| invalid!("{e}"))?);
            for &v in &settings.sweep_speeds {
                if (v - preset).abs() < 1e-9 {
                    continue; // that point is the scenario run
                }
                for &ci in &swept {
                    push(Group::Sweep, kind, ci, Some(v), None)?;
                }
            }
        }
        let draws = settings.mc_draws();
        for kind in CurrentKind::ALL {
            for (i, &(m, d)) in draws.iter().enumerate() {
                for &ci in &drawn {
                    push(Group::MonteCarlo, kind, ci, None, Some((i, m, d)))?;
                }
            }
        }
        Ok(Self {
            settings,
            controllers,
            jobs,
        })
    }

    /// Total simulated time of the study (s).
    pub fn simulated_seconds(&self) -> f64 {
        self.jobs.iter().map(|j| j.scenario.duration).sum()
    }

    /// The jobs of the sweep for one current type and controller, with the scenario run at the preset
    /// speed spliced in, sorted by V_c.
    pub fn sweep_jobs(&self, kind: CurrentKind, controller: usize) -> Vec<&Job> {
        let mut v: Vec<&Job> = self
            .jobs
            .iter()
            .filter(|j| j.current == kind && j.controller == controller)
            .filter(|j| match j.group {
                Group::Sweep => true,
                Group::Scenario => self
                    .settings
                    .sweep_speeds
                    .iter()
                    .any(|&s| (s - j.vc).abs() < 1e-9),
                Group::MonteCarlo => false,
            })
            .collect();
        v.sort_by(|a, b| a.vc.total_cmp(&b.vc));
        v
    }
}

fn names(list: &[(&str, &str)]) -> String {
    list.iter().map(|(n, _)| *n).collect::<Vec<_>>().join(", ")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unknown_law_is_an_error_naming_the_controller() {
        let mut set = dev_set();
        set[1].law = "no-such-law".into();
        let e = Study::new(StudySettings::quick(), set)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("Lyapunov k=0.3/0.4") && e.contains("no-such-law"),
            "{e}"
        );
        assert!(e.contains("1 of 2"), "{e}");
    }

    #[test]
    fn overrides_reach_the_scenario_and_typos_are_rejected() {
        let base = Scenario::preset("paper-constant-current").unwrap();
        let s = dev_set()[1].apply(&base).unwrap();
        assert_eq!((s.guidance.lyapunov.k1, s.guidance.lyapunov.k2), (0.3, 0.4));
        assert_eq!(s.current, base.current);
        let mut bad = dev_set()[1].clone();
        bad.overrides = "[guidance.lyapunov]\nk9 = 1\n".into();
        assert!(bad.apply(&base).is_err());
    }

    #[test]
    fn job_expansion_counts() {
        let s = StudySettings::full();
        let st = Study::new(s.clone(), dev_set()).unwrap();
        let nc = 2;
        // scenario: 2 × nc; sweep: 2 × (11 − 1 reused) × nc; MC: 2 × 10 × nc.
        assert_eq!(st.jobs.len(), 2 * nc + 2 * 10 * nc + 2 * s.mc_count * nc);
        assert_eq!(st.sweep_jobs(CurrentKind::Varying, 1).len(), 11);
        let ids: std::collections::BTreeSet<_> = st.jobs.iter().map(|j| &j.id).collect();
        assert_eq!(ids.len(), st.jobs.len());
        // Common random numbers: draw i identical across controllers and currents.
        let d: Vec<_> = st
            .jobs
            .iter()
            .filter(|j| j.mc_index == Some(3))
            .map(|j| (j.mass_perturbation, j.damping_perturbation))
            .collect();
        assert_eq!(d.len(), 2 * nc);
        assert!(d.iter().all(|x| *x == d[0]) && d[0].0.abs() <= 0.2 && d[0].0 != 0.0);
    }

    #[test]
    fn paper_set_labels_and_roles() {
        let p = paper_set(true);
        assert_eq!(p.len(), 7);
        assert_eq!(p.iter().filter(|c| c.role == Role::Extra).count(), 3);
        // The paper's LNMPC and ours: same law and observer, the paper's selected by one field.
        let base = Scenario::preset("paper-varying-current").unwrap();
        let paper = p.iter().find(|c| c.role == Role::LnmpcPaper).unwrap();
        let ours = p.iter().find(|c| c.role == Role::Lnmpc).unwrap();
        assert_eq!(
            (paper.label.as_str(), ours.label.as_str()),
            ("LNMPC (paper)", "LNMPC")
        );
        for c in [paper, ours] {
            assert_eq!((c.law.as_str(), c.observer.as_str()), ("lnmpc", "aekf"));
        }
        let (a, b) = (paper.apply(&base).unwrap(), ours.apply(&base).unwrap());
        assert_eq!(
            a.guidance.lnmpc,
            vrp_guidance::solver::LnmpcSettings::paper()
        );
        assert_eq!(
            b.guidance.lnmpc,
            vrp_guidance::solver::LnmpcSettings::default()
        );
        // Sweeps take both LNMPCs, the Monte Carlo only the verdicts' three.
        let st = Study::new(StudySettings::quick(), paper_set(false)).unwrap();
        let in_group = |g: Group, r: Role| {
            st.jobs
                .iter()
                .any(|j| j.group == g && st.controllers[j.controller].role == r)
        };
        assert!(in_group(Group::Sweep, Role::LnmpcPaper));
        assert!(!in_group(Group::MonteCarlo, Role::LnmpcPaper));
        assert!(in_group(Group::MonteCarlo, Role::Lnmpc));
    }
}
