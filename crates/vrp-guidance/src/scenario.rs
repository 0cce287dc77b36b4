//! Scenario descriptions: every parameter of a run in one serialisable struct (the TOML file's
//! schema), defaults for every field, validation with field-level errors, the paper's presets, and
//! the builders that turn a scenario into a [`Simulation`] or, for a user's own loop, a
//! [`GuidanceSystem`].
//!
//! Angles in scenario files are in degrees where the field name ends in `_deg`; they are converted
//! to radians once, here. Unknown fields are rejected.

use crate::control::{InnerLoop, NasmcInnerLoop, NasmcSettings, PiGains, PiInnerLoop};
use crate::env::{Current, GaussMarkovCurrent};
use crate::guidance::LnmpcGuidance;
use crate::guidance::{
    AlosSettings, AoLos, AoLosSettings, Guidance, IlosSettings, InputBox, LosGuidance,
    LyapunovGains, LyapunovLaw, PlosSettings, Reference, VrpPi, VrpPiSettings,
};
use crate::model::{NominalDamping, NominalModel, Plant, PlantState, VehicleParams};
use crate::observer::{Aekf, AekfSettings, MeasuredSideslip, SideslipObserver};
use crate::path::{
    Circle, FilletedPolyline, Knots, Lemniscate, Path, StraightLine, WaypointSpline,
};
use crate::sensors::{Navigation, SensorConfig};
use crate::sim::{MissionEnd, MissionSettings, Rates, Simulation, SimulationParts};
use crate::solver::LnmpcSettings;
use crate::system::{GuidanceSystem, GuidanceSystemParts, SystemSettings};
use crate::ConfigError;
use serde::{Deserialize, Serialize};

/// A whole run.
///
/// Start from a preset or from [`Scenario::default`], change fields, and build a [`Simulation`].
/// [`Scenario::validate`] (also run by [`Scenario::build`]) names the offending field and its range.
///
/// ```
/// use vrp_guidance::scenario::{CurrentConfig, Scenario};
///
/// let mut s = Scenario::preset("paper-varying-current")?;
/// // The paper's architecture (Fig. 2): LNMPC guidance, AEKF observer, NASMC inner loop.
/// assert_eq!((s.guidance.law.as_str(), s.observer.kind.as_str(), s.inner_loop.kind.as_str()),
///            ("lnmpc", "aekf", "nasmc"));
/// assert!(matches!(s.current, CurrentConfig::Sinusoidal { speed, .. } if speed == 0.3));
///
/// s.reference.ud = -0.5; // U_d must be > 0
/// let err = s.validate().unwrap_err().to_string();
/// assert!(err.contains("reference.ud") && err.contains("(0, 10] m/s"), "{err}");
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Scenario {
    /// Run name (used for the output folder). Default `"custom"`.
    pub name: String,
    /// Free text.
    pub description: String,
    /// Simulated duration (s), in (0, 10⁷]. Default 370 (paper §6.1).
    pub duration: f64,
    /// Seed for every random element (Gauss–Markov current, sensor noise, Monte Carlo). Default 0.
    pub seed: u64,
    /// The vehicle.
    pub vehicle: VehicleConfig,
    /// Initial conditions.
    pub initial: InitialConfig,
    /// The reference path.
    pub path: PathConfig,
    /// `U_d`, `E_x`.
    pub reference: Reference,
    /// The current.
    pub current: CurrentConfig,
    /// Step sizes.
    pub rates: Rates,
    /// Admissible guidance outputs.
    pub input_box: InputBox,
    /// The guidance law and its parameters.
    pub guidance: GuidanceConfig,
    /// The inner loop and its parameters.
    pub inner_loop: InnerLoopConfig,
    /// The sideslip observer.
    pub observer: ObserverConfig,
    /// The end of an open path: deceleration of the reference point, arrival radius, whether the run
    /// ends there (`end = "at-path-end"`).
    pub mission: MissionSettings,
    /// Sensor models (default: ideal; `docs/sensors.md`).
    pub sensors: SensorConfig,
}

impl Default for Scenario {
    fn default() -> Self {
        Self {
            name: "custom".into(),
            description: String::new(),
            duration: 370.0,
            seed: 0,
            vehicle: VehicleConfig::default(),
            initial: InitialConfig::default(),
            path: PathConfig::default(),
            reference: Reference::default(),
            current: CurrentConfig::default(),
            rates: Rates::default(),
            input_box: InputBox::default(),
            guidance: GuidanceConfig::default(),
            inner_loop: InnerLoopConfig::default(),
            observer: ObserverConfig::default(),
            mission: MissionSettings::default(),
            sensors: SensorConfig::default(),
        }
    }
}

/// Vehicle: a preset as the starting point, any plant coefficient overridden, and the plant
/// perturbation of the model-uncertainty study.
///
/// Every coefficient of [`VehicleParams`] can be set here (same names, SI units); a field that is set
/// replaces the preset's value, for the plant *and* the controllers' nominal model (which is derived
/// from the resolved coefficients as for a preset; only the `*_perturbation` factors are hidden from
/// the controllers). `preset = "custom"` starts from nothing: then every coefficient must be given.
/// `vrpg show` prints the resolved coefficients, so a printed file runs exactly like the preset.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct VehicleConfig {
    /// Preset name: `blucy` (default), `otter`, `remus100`, or `custom` (no preset: every coefficient
    /// given in this section).
    pub preset: String,
    /// Fractional change of every inertia term of the *plant* (not the controllers' model), in
    /// [−0.9, 10]. Default 0.
    pub mass_perturbation: f64,
    /// Fractional change of every damping term of the plant, in [−0.9, 10]. Default 0.
    pub damping_perturbation: f64,
    /// Damping of the controllers' nominal model. Default `linearised-at-reference`.
    pub nominal_damping: NominalDamping,
    /// Rigid-body mass `m` (kg). Overrides the preset's value.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mass: Option<f64>,
    /// Rigid-body first moment `m·x_g` (kg·m). Overrides the preset's value.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mass_xg: Option<f64>,
    /// Total surge inertia `m − X_u̇` (kg), ≥ mass. Overrides the preset's value.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub m11: Option<f64>,
    /// Total sway inertia `m − Y_v̇` (kg), ≥ mass. Overrides the preset's value.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub m22: Option<f64>,
    /// Total yaw inertia `I_z − N_ṙ` (kg·m²). Overrides the preset's value.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub m33: Option<f64>,
    /// Sway–yaw inertia `m·x_g − Y_ṙ` (kg·m); `m22·m33 > m23²`. Overrides the preset's value.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub m23: Option<f64>,
    /// Linear surge damping `−X_u` (N·s/m). Overrides the preset's value.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub d11: Option<f64>,
    /// Linear sway damping `−Y_v` (N·s/m). Overrides the preset's value.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub d22: Option<f64>,
    /// Linear sway-from-yaw damping `−Y_r` (N·s). Overrides the preset's value.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub d23: Option<f64>,
    /// Linear yaw-from-sway damping `−N_v` (N·s). Overrides the preset's value.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub d32: Option<f64>,
    /// Linear yaw damping `−N_r` (N·m·s). Overrides the preset's value.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub d33: Option<f64>,
    /// Quadratic surge damping `−X_|u|u` (N·s²/m²). Overrides the preset's value.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub x_uu: Option<f64>,
    /// Quadratic sway damping `−Y_|v|v` (N·s²/m²). Overrides the preset's value.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub y_vv: Option<f64>,
    /// Quadratic yaw damping `−N_|r|r` (N·m·s²). Overrides the preset's value.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub n_rr: Option<f64>,
    /// Largest forward surge force (N). Overrides the preset's value.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub surge_force_max: Option<f64>,
    /// Largest reverse surge force magnitude (N). Overrides the preset's value.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub surge_force_reverse_max: Option<f64>,
    /// Largest yaw torque magnitude (N·m). Overrides the preset's value.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub yaw_torque_max: Option<f64>,
}

impl Default for VehicleConfig {
    fn default() -> Self {
        Self {
            preset: "blucy".into(),
            mass_perturbation: 0.0,
            damping_perturbation: 0.0,
            nominal_damping: NominalDamping::default(),
            mass: None,
            mass_xg: None,
            m11: None,
            m22: None,
            m33: None,
            m23: None,
            d11: None,
            d22: None,
            d23: None,
            d32: None,
            d33: None,
            x_uu: None,
            y_vv: None,
            n_rr: None,
            surge_force_max: None,
            surge_force_reverse_max: None,
            yaw_torque_max: None,
        }
    }
}

/// The preset name that starts from no preset (every coefficient given in `[vehicle]`).
pub const CUSTOM_VEHICLE: &str = "custom";

impl VehicleConfig {
    fn overrides_mut(&mut self) -> [(&'static str, &mut Option<f64>); 17] {
        [
            ("mass", &mut self.mass),
            ("mass_xg", &mut self.mass_xg),
            ("m11", &mut self.m11),
            ("m22", &mut self.m22),
            ("m33", &mut self.m33),
            ("m23", &mut self.m23),
            ("d11", &mut self.d11),
            ("d22", &mut self.d22),
            ("d23", &mut self.d23),
            ("d32", &mut self.d32),
            ("d33", &mut self.d33),
            ("x_uu", &mut self.x_uu),
            ("y_vv", &mut self.y_vv),
            ("n_rr", &mut self.n_rr),
            ("surge_force_max", &mut self.surge_force_max),
            ("surge_force_reverse_max", &mut self.surge_force_reverse_max),
            ("yaw_torque_max", &mut self.yaw_torque_max),
        ]
    }

    /// The resolved vehicle: the preset with every field that is set replacing its value, validated
    /// (errors name the field, e.g. `vehicle.m33`). The name is the preset's (`custom` without one) and
    /// the provenance says which coefficients differ from the preset.
    pub fn params(&self) -> Result<VehicleParams, ConfigError> {
        let mut me = self.clone();
        let base = if self.preset == CUSTOM_VEHICLE {
            None
        } else {
            Some(
                VehicleParams::preset(&self.preset).ok_or_else(|| ConfigError::UnknownName {
                    field: "vehicle.preset".into(),
                    name: self.preset.clone(),
                    known: format!("{}, {CUSTOM_VEHICLE}", VehicleParams::PRESETS.join(", ")),
                })?,
            )
        };
        let mut p = base.clone().unwrap_or_else(|| VehicleParams {
            name: CUSTOM_VEHICLE.into(),
            provenance: "user-defined in the scenario file".into(),
            ..VehicleParams::blucy()
        });
        let mut changed = Vec::new();
        for ((name, over), (_, coef)) in me.overrides_mut().into_iter().zip(p.coefficients_mut()) {
            match (*over, &base) {
                (Some(v), _) => {
                    ConfigError::require_finite(&format!("vehicle.{name}"), v)?;
                    if v != *coef {
                        changed.push(name);
                    }
                    *coef = v;
                }
                (None, None) => {
                    return Err(ConfigError::Invalid {
                        field: format!("vehicle.{name}"),
                        message: format!(
                            "required when vehicle.preset = '{CUSTOM_VEHICLE}' (there is no preset to take it from)"
                        ),
                    })
                }
                (None, Some(_)) => {}
            }
        }
        if base.is_some() && !changed.is_empty() {
            p.provenance = format!(
                "{}; changed in the scenario: {}",
                p.provenance,
                changed.join(", ")
            );
        }
        p.validate()?;
        Ok(p)
    }

    /// This section with every coefficient written out (the resolved values of [`Self::params`]).
    pub fn resolved(&self) -> Result<Self, ConfigError> {
        let mut p = self.params()?;
        let mut out = self.clone();
        for ((_, over), (_, coef)) in out.overrides_mut().into_iter().zip(p.coefficients_mut()) {
            *over = Some(*coef);
        }
        Ok(out)
    }
}

/// Initial pose and ground-referenced velocity.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct InitialConfig {
    /// North (m). Default 20 (paper §6.1).
    pub x: f64,
    /// East (m). Default 0.
    pub y: f64,
    /// Heading (deg). Default 0.
    pub psi_deg: f64,
    /// Surge speed over ground (m/s). Default 0.
    pub u: f64,
    /// Sway speed over ground (m/s). Default 0.
    pub v: f64,
    /// Yaw rate (rad/s). Default 0.
    pub r: f64,
}

impl Default for InitialConfig {
    fn default() -> Self {
        Self {
            x: 20.0,
            y: 0.0,
            psi_deg: 0.0,
            u: 0.0,
            v: 0.0,
            r: 0.0,
        }
    }
}

/// The reference path.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "kebab-case", deny_unknown_fields)]
pub enum PathConfig {
    /// Circle, Eqs. (76)–(77).
    Circle {
        /// Centre `[x, y]` (m). Default origin.
        #[serde(default)]
        center: [f64; 2],
        /// Radius (m) > 0. Default 30.
        #[serde(default = "default_radius")]
        radius: f64,
        /// Initial path parameter ζ(0) (rad). Default 0.
        #[serde(default)]
        zeta0: f64,
    },
    /// Straight line; ζ is arc length.
    Line {
        /// A point on the line (m).
        #[serde(default)]
        start: [f64; 2],
        /// Direction (deg from North).
        #[serde(default)]
        course_deg: f64,
        /// ζ(0) (m).
        #[serde(default)]
        zeta0: f64,
    },
    /// C² natural cubic spline through waypoints; ζ is the knot parameter (√m with the default
    /// centripetal knots, ≈ arc length in m with chord-length knots).
    Spline {
        /// Waypoints `[[x, y], ...]` (m, NED), ≥ 2; or give `waypoints_file`.
        #[serde(default)]
        waypoints: Vec<[f64; 2]>,
        /// A file of waypoints (CSV of `x, y` in m, or a GeoJSON `LineString` in WGS-84 longitude/
        /// latitude), read by the front end (`vrpg`), relative to the scenario file; the core reads no
        /// files and needs `waypoints` filled in.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        waypoints_file: Option<String>,
        /// Datum `[latitude, longitude]` (deg) of the local NED frame for a GeoJSON file. Default: its
        /// first point.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        datum: Option<[f64; 2]>,
        /// Knot spacing `uniform`, `chord-length` or `centripetal` (default; follows routes with long and
        /// short legs most closely, see docs/vehicles.md "Paths").
        #[serde(default)]
        knots: Knots,
        /// ζ(0).
        #[serde(default)]
        zeta0: f64,
    },
    /// Straight legs through waypoints joined by circular fillets (C¹; ζ is arc length, m). The LOS
    /// laws follow the straight legs with MSS's waypoint switching; the VRP laws follow the filleted
    /// path.
    Polyline {
        /// Waypoints `[[x, y], ...]` (m, NED), ≥ 2; or give `waypoints_file`.
        #[serde(default)]
        waypoints: Vec<[f64; 2]>,
        /// A waypoint file, as for `spline`.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        waypoints_file: Option<String>,
        /// Datum `[latitude, longitude]` (deg) for a GeoJSON file. Default: its first point.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        datum: Option<[f64; 2]>,
        /// Radius of the fillets joining the legs (m) > 0. Default 10. A warning is given below the
        /// turning radius `U_d/r_max`.
        #[serde(default = "default_fillet")]
        fillet_radius: f64,
        /// Radius of acceptance `R_switch` of the LOS laws' waypoint switching (m), below the shortest
        /// leg. Default 5.
        #[serde(default = "default_acceptance")]
        acceptance_radius: f64,
        /// ζ(0) (m of arc length).
        #[serde(default)]
        zeta0: f64,
    },
    /// Lemniscate of Gerono.
    Lemniscate {
        /// Centre (m).
        #[serde(default)]
        center: [f64; 2],
        /// Half-length (m) > 0.
        a: f64,
        /// Width factor (m) > 0.
        b: f64,
        /// ζ(0).
        #[serde(default)]
        zeta0: f64,
    },
}

fn default_radius() -> f64 {
    30.0
}
fn default_fillet() -> f64 {
    10.0
}
fn default_acceptance() -> f64 {
    5.0
}

impl Default for PathConfig {
    fn default() -> Self {
        PathConfig::Circle {
            center: [0.0, 0.0],
            radius: 30.0,
            zeta0: 0.0,
        }
    }
}

pub use crate::path::{MAX_COORDINATE, MIN_PATH_SCALE};

fn require_point(field: &str, p: [f64; 2]) -> Result<(), ConfigError> {
    ConfigError::require_in_range(
        &format!("{field}[0]"),
        p[0],
        -MAX_COORDINATE,
        MAX_COORDINATE,
    )?;
    ConfigError::require_in_range(
        &format!("{field}[1]"),
        p[1],
        -MAX_COORDINATE,
        MAX_COORDINATE,
    )
}

fn check_points(waypoints: &[[f64; 2]], file: &Option<String>) -> Result<(), ConfigError> {
    if let (true, Some(f)) = (waypoints.is_empty(), file) {
        return Err(ConfigError::Invalid {
            field: "path.waypoints_file".into(),
            message: format!(
                "{f:?} has not been read: the core library reads no files; load the scenario with vrpg \
                 (or fill path.waypoints)"
            ),
        });
    }
    for (i, w) in waypoints.iter().enumerate() {
        require_point(&format!("path.waypoints[{i}]"), *w)?;
    }
    Ok(())
}

impl PathConfig {
    /// ζ(0) as given in the file.
    pub fn zeta0(&self) -> f64 {
        match self {
            PathConfig::Circle { zeta0, .. }
            | PathConfig::Line { zeta0, .. }
            | PathConfig::Spline { zeta0, .. }
            | PathConfig::Polyline { zeta0, .. }
            | PathConfig::Lemniscate { zeta0, .. } => *zeta0,
        }
    }

    /// The waypoint list, its file and datum of a waypoint path (`spline`, `polyline`), mutable: how
    /// a front end fills `waypoints` from `waypoints_file`.
    #[allow(clippy::type_complexity)]
    pub fn waypoint_source_mut(
        &mut self,
    ) -> Option<(
        &mut Vec<[f64; 2]>,
        &mut Option<String>,
        &mut Option<[f64; 2]>,
    )> {
        match self {
            PathConfig::Spline {
                waypoints,
                waypoints_file,
                datum,
                ..
            }
            | PathConfig::Polyline {
                waypoints,
                waypoints_file,
                datum,
                ..
            } => Some((waypoints, waypoints_file, datum)),
            _ => None,
        }
    }

    /// Build the path and ζ(0); every field is range-checked here (names as in the scenario file).
    pub fn build(&self) -> Result<(Box<dyn Path>, f64), ConfigError> {
        // ζ is an angle (circle, lemniscate), an arc length (line) or a knot index (spline): bounded
        // by the same magnitude as a coordinate so ζ + ζ̇·h keeps its precision.
        ConfigError::require_in_range("path.zeta0", self.zeta0(), -MAX_COORDINATE, MAX_COORDINATE)?;
        Ok(match self {
            PathConfig::Circle {
                center,
                radius,
                zeta0,
            } => {
                require_point("path.center", *center)?;
                ConfigError::require_in_range(
                    "path.radius",
                    *radius,
                    MIN_PATH_SCALE,
                    MAX_COORDINATE,
                )?;
                (Box::new(Circle::new(*center, *radius)?), *zeta0)
            }
            PathConfig::Line {
                start,
                course_deg,
                zeta0,
            } => {
                require_point("path.start", *start)?;
                ConfigError::require_finite("path.course_deg", *course_deg)?;
                (
                    Box::new(StraightLine {
                        start: *start,
                        course: crate::math::ssa(course_deg.to_radians()),
                    }),
                    *zeta0,
                )
            }
            PathConfig::Spline {
                waypoints,
                waypoints_file,
                knots,
                zeta0,
                ..
            } => {
                check_points(waypoints, waypoints_file)?;
                (
                    Box::new(WaypointSpline::with_knots(waypoints, *knots)?),
                    *zeta0,
                )
            }
            PathConfig::Polyline {
                waypoints,
                waypoints_file,
                fillet_radius,
                acceptance_radius,
                zeta0,
                ..
            } => {
                check_points(waypoints, waypoints_file)?;
                (
                    Box::new(FilletedPolyline::new(
                        waypoints,
                        *fillet_radius,
                        *acceptance_radius,
                    )?),
                    *zeta0,
                )
            }
            PathConfig::Lemniscate {
                center,
                a,
                b,
                zeta0,
            } => {
                require_point("path.center", *center)?;
                ConfigError::require_in_range("path.a", *a, MIN_PATH_SCALE, MAX_COORDINATE)?;
                ConfigError::require_in_range("path.b", *b, MIN_PATH_SCALE, MAX_COORDINATE)?;
                (
                    Box::new(Lemniscate {
                        center: *center,
                        a: *a,
                        b: *b,
                    }),
                    *zeta0,
                )
            }
        })
    }
}

/// The current (Fossen convention: direction the water flows toward, from North).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "kebab-case", deny_unknown_fields)]
pub enum CurrentConfig {
    /// No current.
    #[default]
    None,
    /// Constant.
    Constant {
        /// Speed (m/s) in [0, 10].
        speed: f64,
        /// Direction (deg).
        direction_deg: f64,
    },
    /// Sinusoidal direction, Eq. (78).
    Sinusoidal {
        /// Speed (m/s).
        speed: f64,
        /// Amplitude A (deg). Default 105.
        #[serde(default = "default_amplitude")]
        amplitude_deg: f64,
        /// ω (rad/s). Default 0.1.
        #[serde(default = "default_omega")]
        omega: f64,
        /// θ_bias (deg). Default −75.
        #[serde(default = "default_bias")]
        bias_deg: f64,
        /// Phase φ of `A sin(ω t + φ)` (deg). Default 0, as in Eq. (78); not in the paper.
        #[serde(default)]
        phase_deg: f64,
    },
    /// First-order Gauss–Markov speed and direction.
    GaussMarkov {
        /// Mean speed (m/s).
        speed: f64,
        /// Mean direction (deg).
        direction_deg: f64,
        /// μ of the speed (1/s). Default 0.01.
        #[serde(default = "default_mu")]
        mu_speed: f64,
        /// μ of the direction (1/s). Default 0.01.
        #[serde(default = "default_mu")]
        mu_direction: f64,
        /// Speed noise (m/s/√s). Default 0.005.
        #[serde(default = "default_sigma_speed")]
        sigma_speed: f64,
        /// Direction noise (deg/√s). Default 1.
        #[serde(default = "default_sigma_dir")]
        sigma_direction_deg: f64,
        /// Speed cap (m/s). Default 2 × mean (at least the mean).
        #[serde(default)]
        speed_max: Option<f64>,
    },
}

/// Largest current speed accepted (m/s).
pub const MAX_CURRENT_SPEED: f64 = 10.0;

fn default_amplitude() -> f64 {
    105.0
}
fn default_omega() -> f64 {
    0.1
}
fn default_bias() -> f64 {
    -75.0
}
fn default_mu() -> f64 {
    0.01
}
fn default_sigma_speed() -> f64 {
    0.005
}
fn default_sigma_dir() -> f64 {
    1.0
}

impl CurrentConfig {
    /// Build the current model (seeded with `seed` where stochastic).
    pub fn build(&self, seed: u64) -> Result<Current, ConfigError> {
        self.validate()?;
        let c = match self {
            CurrentConfig::None => Current::Constant {
                speed: 0.0,
                direction: 0.0,
            },
            CurrentConfig::Constant {
                speed,
                direction_deg,
            } => Current::Constant {
                speed: *speed,
                direction: direction_deg.to_radians(),
            },
            CurrentConfig::Sinusoidal {
                speed,
                amplitude_deg,
                omega,
                bias_deg,
                phase_deg,
            } => Current::SinusoidalDirection {
                speed: *speed,
                amplitude: amplitude_deg.to_radians(),
                omega: *omega,
                bias: bias_deg.to_radians(),
                phase: phase_deg.to_radians(),
            },
            CurrentConfig::GaussMarkov {
                speed,
                direction_deg,
                mu_speed,
                mu_direction,
                sigma_speed,
                sigma_direction_deg,
                speed_max,
            } => Current::GaussMarkov(GaussMarkovCurrent::new(
                *speed,
                direction_deg.to_radians(),
                *mu_speed,
                *mu_direction,
                *sigma_speed,
                sigma_direction_deg.to_radians(),
                // Default cap 2 × mean, kept within the accepted range.
                speed_max.unwrap_or((2.0 * speed).min(MAX_CURRENT_SPEED)),
                seed,
            )),
        };
        c.validate()?;
        Ok(c)
    }

    /// Range-check every field, naming it as in the scenario file (degrees where the name ends in
    /// `_deg`). The physical model's own [`Current::validate`] runs again on the converted values.
    pub fn validate(&self) -> Result<(), ConfigError> {
        use ConfigError as E;
        // Direction angles only enter through sin/cos; any finite value is meaningful and is wrapped.
        match self {
            CurrentConfig::None => Ok(()),
            CurrentConfig::Constant {
                speed,
                direction_deg,
            } => {
                E::require_in_range_unit("current.speed", *speed, 0.0, MAX_CURRENT_SPEED, "m/s")?;
                E::require_finite("current.direction_deg", *direction_deg)
            }
            CurrentConfig::Sinusoidal {
                speed,
                amplitude_deg,
                omega,
                bias_deg,
                phase_deg,
            } => {
                E::require_in_range_unit("current.speed", *speed, 0.0, MAX_CURRENT_SPEED, "m/s")?;
                E::require_in_range_unit(
                    "current.amplitude_deg",
                    *amplitude_deg,
                    -360.0,
                    360.0,
                    "deg",
                )?;
                E::require_in_range_unit("current.omega", *omega, 0.0, 100.0, "rad/s")?;
                E::require_finite("current.bias_deg", *bias_deg)?;
                E::require_in_range_unit("current.phase_deg", *phase_deg, -360.0, 360.0, "deg")
            }
            CurrentConfig::GaussMarkov {
                speed,
                direction_deg,
                mu_speed,
                mu_direction,
                sigma_speed,
                sigma_direction_deg,
                speed_max,
            } => {
                E::require_in_range_unit("current.speed", *speed, 0.0, MAX_CURRENT_SPEED, "m/s")?;
                E::require_finite("current.direction_deg", *direction_deg)?;
                E::require_in_range("current.mu_speed", *mu_speed, 0.0, 10.0)?;
                E::require_in_range("current.mu_direction", *mu_direction, 0.0, 10.0)?;
                E::require_in_range("current.sigma_speed", *sigma_speed, 0.0, 10.0)?;
                E::require_in_range(
                    "current.sigma_direction_deg",
                    *sigma_direction_deg,
                    0.0,
                    360.0,
                )?;
                if let Some(m) = speed_max {
                    E::require_in_range("current.speed_max", *m, *speed, MAX_CURRENT_SPEED)?;
                }
                Ok(())
            }
        }
    }

    /// The same current with its speed replaced (for the robustness sweep).
    pub fn with_speed(&self, v: f64) -> Self {
        let mut c = self.clone();
        match &mut c {
            CurrentConfig::None => {
                c = CurrentConfig::Constant {
                    speed: v,
                    direction_deg: 0.0,
                };
            }
            CurrentConfig::Constant { speed, .. }
            | CurrentConfig::Sinusoidal { speed, .. }
            | CurrentConfig::GaussMarkov { speed, .. } => *speed = v,
        }
        c
    }
}

/// Guidance law choice and the parameters of every law (only the chosen law's are used).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct GuidanceConfig {
    /// Law name; see [`GUIDANCE_REGISTRY`]. Default `lyapunov`.
    pub law: String,
    /// Gains of the auxiliary law (43), also used as the LNMPC's CLF reference and fallback.
    pub lyapunov: LyapunovGains,
    /// VRP-PI gains (`vrp-pi`).
    pub vrp_pi: VrpPiSettings,
    /// AO-LOS settings (`ao-los`).
    pub ao_los: AoLosSettings,
    /// PLOS settings (`plos`).
    pub plos: PlosSettings,
    /// ILOS settings (`ilos`).
    pub ilos: IlosSettings,
    /// ALOS settings (`alos`).
    pub alos: AlosSettings,
    /// LNMPC settings (paper Eq. 39), used when `law = "lnmpc"`.
    pub lnmpc: LnmpcSettings,
}

impl Default for GuidanceConfig {
    fn default() -> Self {
        Self {
            law: "lyapunov".into(),
            lyapunov: LyapunovGains::default(),
            vrp_pi: VrpPiSettings::default(),
            ao_los: AoLosSettings::default(),
            plos: PlosSettings::default(),
            ilos: IlosSettings::default(),
            alos: AlosSettings::default(),
            lnmpc: LnmpcSettings::default(),
        }
    }
}

/// Inner-loop choice and parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct InnerLoopConfig {
    /// Loop name; see [`INNER_LOOP_REGISTRY`]. Default `pi`.
    pub kind: String,
    /// PI gains.
    pub pi: PiGains,
    /// Neural adaptive sliding-mode settings (used when `kind = "nasmc"`).
    pub nasmc: NasmcSettings,
}

impl Default for InnerLoopConfig {
    fn default() -> Self {
        Self {
            kind: "pi".into(),
            pi: PiGains::default(),
            nasmc: NasmcSettings::default(),
        }
    }
}

/// Sideslip observer choice and parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ObserverConfig {
    /// Observer name; see [`OBSERVER_REGISTRY`]. Default `none`.
    pub kind: String,
    /// AEKF settings (used when `kind = "aekf"`).
    pub aekf: AekfSettings,
}

impl Default for ObserverConfig {
    fn default() -> Self {
        Self {
            kind: "none".into(),
            aekf: AekfSettings::default(),
        }
    }
}

/// One entry of a component registry: everything the rest of the project knows about a component
/// (its name in scenario files and on the command line, its label in tables and legends, a one-line
/// description for `vrpg presets` and `--help`) and how it is built from a scenario.
///
/// Adding a guidance law, an inner loop or an observer is its module plus one entry in
/// [`GUIDANCE_REGISTRY`], [`INNER_LOOP_REGISTRY`] or [`OBSERVER_REGISTRY`]: validation (every section of a scenario is checked,
/// see [`Scenario::validate`]), construction, the CLI's help and value check, and the study's list of
/// extra controllers are all derived from these slices.
pub struct Component<T: 'static> {
    /// Name in scenario files (`guidance.law`, `inner_loop.kind`, `observer.kind`) and on the command
    /// line.
    pub name: &'static str,
    /// Short label for tables and figure legends.
    pub label: &'static str,
    /// One-line description.
    pub help: &'static str,
    /// Validate this component's section of the scenario and build it.
    pub build: fn(&Scenario) -> Result<T, ConfigError>,
}

impl<T> std::fmt::Debug for Component<T> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Component")
            .field("name", &self.name)
            .field("label", &self.label)
            .finish_non_exhaustive()
    }
}

/// The entry named `name`, or the field-named error listing the known names.
pub fn lookup<'a, T>(
    registry: &'a [Component<T>],
    field: &str,
    name: &str,
) -> Result<&'a Component<T>, ConfigError> {
    registry
        .iter()
        .find(|c| c.name == name)
        .ok_or_else(|| ConfigError::UnknownName {
            field: field.into(),
            name: name.into(),
            known: names(registry).join(", "),
        })
}

/// The names of a registry, in registry order.
pub fn names<T>(registry: &[Component<T>]) -> Vec<&'static str> {
    registry.iter().map(|c| c.name).collect()
}

/// `(name, help)` of every entry (a derived view for callers that want pairs).
const fn pairs<T, const N: usize>(registry: &[Component<T>]) -> [(&'static str, &'static str); N] {
    let mut out = [("", ""); N];
    let mut i = 0;
    while i < N {
        out[i] = (registry[i].name, registry[i].help);
        i += 1;
    }
    out
}

/// The guidance laws (`guidance.law`, `--guidance`).
pub const GUIDANCE_REGISTRY: &[Component<Box<dyn Guidance>>] = &[
    Component {
        name: "lyapunov",
        label: "Lyapunov (43)",
        help: "auxiliary Lyapunov law, paper Eq. (43), clipped into the input box",
        build: |s| {
            let g = &s.guidance;
            g.lyapunov.validate("guidance.lyapunov")?;
            Ok(Box::new(LyapunovLaw { gains: g.lyapunov }))
        },
    },
    Component {
        name: "vrp-pi",
        label: "VRP-PI",
        help: "VRP-PI: PI kinematic law on the VRP errors (paper's baseline, after Degorre et al. 2024a; reconstruction)",
        build: |s| {
            let g = &s.guidance;
            g.vrp_pi.validate("guidance.vrp_pi")?;
            Ok(Box::new(VrpPi::new(g.vrp_pi)))
        },
    },
    Component {
        name: "ao-los",
        label: "AO-LOS",
        help: "AO-LOS: LOS with a Besancon adaptive sideslip observer (paper's baseline, after Martinovic et al. 2024; reconstruction)",
        build: |s| Ok(Box::new(AoLos::new(s.guidance.ao_los)?)),
    },
    Component {
        name: "plos",
        label: "PLOS",
        help: "PLOS: proportional LOS course law on the closest point (Fossen 2021, MSS LOSchi.m)",
        build: |s| {
            let g = &s.guidance;
            g.plos.validate("guidance.plos")?;
            Ok(Box::new(LosGuidance::plos(&g.plos)))
        },
    },
    Component {
        name: "ilos",
        label: "ILOS",
        help: "ILOS: integral LOS heading law (Borhaug et al. 2008, MSS ILOSpsi.m)",
        build: |s| {
            let g = &s.guidance;
            g.ilos.validate("guidance.ilos")?;
            Ok(Box::new(LosGuidance::ilos(&g.ilos)))
        },
    },
    Component {
        name: "alos",
        label: "ALOS",
        help: "ALOS: adaptive LOS heading law with projection (Fossen 2023, Fossen & Aguiar 2024, MSS ALOSpsi.m)",
        build: |s| {
            let g = &s.guidance;
            g.alos.validate("guidance.alos")?;
            Ok(Box::new(LosGuidance::alos(&g.alos)))
        },
    },
    Component {
        name: "lnmpc",
        label: "LNMPC",
        help: "Lyapunov-constrained NMPC, paper Eq. (39) (PANOC solver, falls back to Eq. 43)",
        build: |s| {
            let g = &s.guidance;
            g.lyapunov.validate("guidance.lyapunov")?;
            Ok(Box::new(LnmpcGuidance::new(s.lnmpc_settings()?, g.lyapunov)?))
        },
    },
];

/// The inner loops (`inner_loop.kind`, `--inner-loop`).
pub const INNER_LOOP_REGISTRY: &[Component<Box<dyn InnerLoop>>] = &[
    Component {
        name: "pi",
        label: "PI",
        help: "model-based PI speed / yaw-rate loop on the nominal model",
        build: |s| {
            s.inner_loop.pi.validate()?;
            Ok(Box::new(PiInnerLoop::new(s.inner_loop.pi, s.nominal_model()?)))
        },
    },
    Component {
        name: "nasmc",
        label: "NASMC",
        help: "neural adaptive sliding-mode loop, paper Eqs. (63)-(72), boundary layer and sigma-modification",
        build: |s| Ok(Box::new(NasmcInnerLoop::new(s.inner_loop.nasmc, s.nominal_model()?)?)),
    },
];

/// The sideslip observers (`observer.kind`, `--observer`); `none` builds no observer.
pub const OBSERVER_REGISTRY: &[Component<Option<Box<dyn SideslipObserver>>>] = &[
    Component {
        name: "none",
        label: "none",
        help: "no observer: beta_hat = 0",
        build: |_| Ok(None),
    },
    Component {
        name: "aekf",
        label: "AEKF",
        help: "adaptive Kalman-like sideslip observer, paper Eq. (25), on the exact VRP kinematics",
        build: |s| Ok(Some(Box::new(Aekf::new(s.observer.aekf)?))),
    },
    Component {
        name: "measured",
        label: "measured",
        help: "no filter: beta_hat = atan2(v, u) of the measured ground velocity (for testing the AEKF's rationale, paper Sect. 4)",
        build: |_| Ok(Some(Box::new(MeasuredSideslip::new()))),
    },
];

/// `(name, help)` of [`GUIDANCE_REGISTRY`], derived from it.
pub const GUIDANCE_LAWS: &[(&str, &str)] =
    &pairs::<_, { GUIDANCE_REGISTRY.len() }>(GUIDANCE_REGISTRY);
/// `(name, help)` of [`INNER_LOOP_REGISTRY`], derived from it.
pub const INNER_LOOPS: &[(&str, &str)] =
    &pairs::<_, { INNER_LOOP_REGISTRY.len() }>(INNER_LOOP_REGISTRY);
/// `(name, help)` of [`OBSERVER_REGISTRY`], derived from it.
pub const OBSERVERS: &[(&str, &str)] = &pairs::<_, { OBSERVER_REGISTRY.len() }>(OBSERVER_REGISTRY);

/// Longest run name accepted (bytes of UTF-8, as filesystems count: a name becomes a folder name, and
/// vrpg's hidden work folder beside it must still fit in the 255-byte limit of a file name).
pub const MAX_NAME_LEN: usize = 200;

/// A run name is used to name output folders (`vrpg run` writes `OUT/NAME/`; a study may nest
/// `group/id` names), so it must be a *relative path that stays inside* the output folder: 1–200
/// bytes, no control characters or backslashes, not starting with `/`, and `/`-separated
/// components that are non-empty and do not start with `.` (so no `.`/`..`, and no clash with the
/// hidden `.NAME.vrpg-staging` work folders).
pub fn validate_name(name: &str) -> Result<(), ConfigError> {
    let bad = |why: &str| ConfigError::Invalid {
        field: "name".into(),
        message: format!(
            "{name:?} {why}; a name is a relative path inside the output folder: 1-{MAX_NAME_LEN} \
             bytes, '/'-separated parts that are non-empty and do not start with '.', no control \
             characters or backslashes"
        ),
    };
    if name.is_empty() {
        return Err(bad("is empty"));
    }
    if name.len() > MAX_NAME_LEN {
        return Err(bad(&format!("is too long ({} bytes)", name.len())));
    }
    if let Some(c) = name.chars().find(|c| c.is_control() || *c == '\\') {
        return Err(bad(&format!("contains {c:?}")));
    }
    if name.starts_with('/') {
        return Err(bad("is an absolute path"));
    }
    if name
        .split('/')
        .any(|part| part.is_empty() || part.starts_with('.'))
    {
        return Err(bad("has an empty part or a part starting with '.'"));
    }
    Ok(())
}

/// Built-in scenario presets by name, with a description.
pub const PRESETS: &[(&str, &str)] = &[
    ("paper-constant-current", "paper Sect. 6.1 (i): circle R = 30 m, constant current 0.3 m/s toward 30 deg, 370 s"),
    ("paper-varying-current", "paper Sect. 6.1 (ii): circle R = 30 m, 0.3 m/s, direction 105 sin(0.1 t) - 75 deg (Eq. 78), 370 s"),
    ("paper-varying-current-noisy", "paper Sect. 6.1 (ii) with the documented realistic sensors ([sensors] enabled = true: 1 Hz GNSS-class position, 10 Hz gyrocompass, DVL, rate gyro; docs/sensors.md)"),
    ("paper-varying-current-noisy-kalman", "paper-varying-current-noisy with the navigation filters ([sensors] navigation = \"kalman\": dead reckoning on the DVL between position fixes, gyro-aided heading; docs/sensors.md)"),
    ("survey-lawnmower", "lawn-mower survey: Otter, 9 straight legs (5 lanes of 100 m, 20 m apart) with 8 m fillets, constant current 0.15 m/s toward 45 deg, ends at the path end (<= 1500 s)"),
];

fn known(list: &[(&str, &str)]) -> String {
    list.iter().map(|(n, _)| *n).collect::<Vec<_>>().join(", ")
}

fn unknown(field: &str, name: &str, list: &[(&str, &str)]) -> ConfigError {
    ConfigError::UnknownName {
        field: field.into(),
        name: name.into(),
        known: known(list),
    }
}

impl Scenario {
    /// A built-in preset by name.
    pub fn preset(name: &str) -> Result<Self, ConfigError> {
        // The paper's architecture (Fig. 2): the LNMPC (Eq. 39) fed by the AEKF sideslip observer
        // (Eq. 25), with the neural adaptive sliding-mode inner loop (Eqs. 63-72).
        let base = Scenario {
            duration: 370.0,
            guidance: GuidanceConfig {
                law: "lnmpc".into(),
                ..GuidanceConfig::default()
            },
            observer: ObserverConfig {
                kind: "aekf".into(),
                ..ObserverConfig::default()
            },
            inner_loop: InnerLoopConfig {
                kind: "nasmc".into(),
                ..InnerLoopConfig::default()
            },
            ..Scenario::default()
        };
        match name {
            "paper-constant-current" => Ok(Scenario {
                name: name.into(),
                description: PRESETS[0].1.into(),
                current: CurrentConfig::Constant {
                    speed: 0.3,
                    direction_deg: 30.0,
                },
                ..base
            }),
            "paper-varying-current"
            | "paper-varying-current-noisy"
            | "paper-varying-current-noisy-kalman" => {
                let noisy = name != "paper-varying-current";
                let kalman = name.ends_with("-kalman");
                let index = 1 + noisy as usize + kalman as usize;
                Ok(Scenario {
                    name: name.into(),
                    description: PRESETS[index].1.into(),
                    current: CurrentConfig::Sinusoidal {
                        speed: 0.3,
                        amplitude_deg: 105.0,
                        omega: 0.1,
                        bias_deg: -75.0,
                        phase_deg: 0.0,
                    },
                    sensors: SensorConfig {
                        navigation: if kalman {
                            Navigation::Kalman
                        } else {
                            Navigation::Hold
                        },
                        ..if noisy {
                            SensorConfig::realistic()
                        } else {
                            SensorConfig::default()
                        }
                    },
                    ..base
                })
            }
            "survey-lawnmower" => Ok(Scenario {
                name: name.into(),
                description: PRESETS[4].1.into(),
                duration: 1500.0,
                vehicle: VehicleConfig {
                    preset: "otter".into(),
                    ..VehicleConfig::default()
                },
                initial: InitialConfig {
                    x: -10.0,
                    y: -5.0,
                    ..InitialConfig::default()
                },
                path: PathConfig::Polyline {
                    waypoints: vec![
                        [0.0, 0.0],
                        [100.0, 0.0],
                        [100.0, 20.0],
                        [0.0, 20.0],
                        [0.0, 40.0],
                        [100.0, 40.0],
                        [100.0, 60.0],
                        [0.0, 60.0],
                        [0.0, 80.0],
                        [100.0, 80.0],
                    ],
                    waypoints_file: None,
                    datum: None,
                    fillet_radius: 8.0,
                    acceptance_radius: 5.0,
                    zeta0: 0.0,
                },
                current: CurrentConfig::Constant {
                    speed: 0.15,
                    direction_deg: 45.0,
                },
                mission: MissionSettings {
                    end: MissionEnd::AtPathEnd,
                    ..MissionSettings::default()
                },
                ..base
            }),
            _ => Err(unknown("preset", name, PRESETS)),
        }
    }

    /// The vehicle parameters of the plant (the resolved vehicle with the perturbation applied).
    pub fn plant_params(&self) -> Result<VehicleParams, ConfigError> {
        let base = self.vehicle.params()?;
        ConfigError::require_in_range(
            "vehicle.mass_perturbation",
            self.vehicle.mass_perturbation,
            -0.9,
            10.0,
        )?;
        ConfigError::require_in_range(
            "vehicle.damping_perturbation",
            self.vehicle.damping_perturbation,
            -0.9,
            10.0,
        )?;
        Ok(base.perturbed(
            self.vehicle.mass_perturbation,
            self.vehicle.damping_perturbation,
        ))
    }

    /// This scenario with the vehicle's coefficients written out ([`VehicleConfig::resolved`]): what
    /// `vrpg show` prints and `summary.json` records.
    pub fn resolved(&self) -> Result<Self, ConfigError> {
        Ok(Self {
            vehicle: self.vehicle.resolved()?,
            ..self.clone()
        })
    }

    /// The controllers' nominal model (from the resolved, *unperturbed* vehicle: the controllers do not
    /// know the perturbation).
    pub fn nominal_model(&self) -> Result<NominalModel, ConfigError> {
        let base = self.vehicle.params()?;
        let r_ref = match &self.path {
            PathConfig::Circle { radius, .. } => self.reference.ud / radius,
            _ => 0.0,
        };
        Ok(NominalModel::from_params(
            &base,
            self.vehicle.nominal_damping,
            self.reference.ud,
            r_ref,
        ))
    }

    /// Check every field; the first problem found is returned, naming its field.
    pub fn validate(&self) -> Result<(), ConfigError> {
        validate_name(&self.name)?;
        if !(self.duration > 0.0 && self.duration <= 1e7) {
            return Err(ConfigError::OutOfRange {
                field: "duration".into(),
                value: self.duration,
                allowed: "(0, 1e7] s".into(),
            });
        }
        self.plant_params()?.validate()?;
        let i = &self.initial;
        ConfigError::require_in_range_unit("initial.x", i.x, -MAX_COORDINATE, MAX_COORDINATE, "m")?;
        ConfigError::require_in_range_unit("initial.y", i.y, -MAX_COORDINATE, MAX_COORDINATE, "m")?;
        // The heading only enters through sin/cos and is wrapped by ssa once, in build().
        ConfigError::require_finite("initial.psi_deg", i.psi_deg)?;
        for (f, v) in [("initial.u", i.u), ("initial.v", i.v), ("initial.r", i.r)] {
            ConfigError::require_in_range(f, v, -20.0, 20.0)?;
        }
        self.path.build()?;
        self.reference.validate()?;
        self.current.build(self.seed)?;
        let (_, _) = self.rates.validate()?;
        if self.duration < self.rates.guidance_dt {
            return Err(ConfigError::Invalid {
                field: "duration".into(),
                message: format!(
                    "{} s is shorter than one guidance step ({} s)",
                    self.duration, self.rates.guidance_dt
                ),
            });
        }
        self.input_box.validate()?;
        self.mission.validate()?;
        if self.mission.end == MissionEnd::AtPathEnd && self.path.build()?.0.end().is_none() {
            return Err(ConfigError::Invalid {
                field: "mission.end".into(),
                message: "at-path-end needs an open path with an end (spline or polyline)".into(),
            });
        }
        self.sensors.validate(self.rates.plant_dt)?;
        // Every component's section is checked, not only the selected one: a NaN or an out-of-range
        // value in a section that is not used now would surface the day a user switches to it.
        self.build_guidance()?;
        self.build_inner_loop()?;
        self.build_observer()?;
        for c in GUIDANCE_REGISTRY {
            (c.build)(self)?;
        }
        for c in INNER_LOOP_REGISTRY {
            (c.build)(self)?;
        }
        for c in OBSERVER_REGISTRY {
            (c.build)(self)?;
        }
        Ok(())
    }

    /// The guidance law named in `guidance.law` (built by its [`GUIDANCE_REGISTRY`] entry).
    pub fn build_guidance(&self) -> Result<Box<dyn Guidance>, ConfigError> {
        (lookup(GUIDANCE_REGISTRY, "guidance.law", &self.guidance.law)?.build)(self)
    }

    /// The inner loop named in `inner_loop.kind` (built by its [`INNER_LOOP_REGISTRY`] entry).
    pub fn build_inner_loop(&self) -> Result<Box<dyn InnerLoop>, ConfigError> {
        (lookup(
            INNER_LOOP_REGISTRY,
            "inner_loop.kind",
            &self.inner_loop.kind,
        )?
        .build)(self)
    }

    /// The observer named in `observer.kind` (built by its [`OBSERVER_REGISTRY`] entry).
    pub fn build_observer(&self) -> Result<Option<Box<dyn SideslipObserver>>, ConfigError> {
        (lookup(OBSERVER_REGISTRY, "observer.kind", &self.observer.kind)?.build)(self)
    }

    /// The settings of the guidance system for this scenario's rates:
    /// [`SystemSettings::for_period`]`(rates.guidance_dt, rates.plant_dt)` with the scenario's
    /// `mission`, as the simulator uses.
    pub fn system_settings(&self) -> Result<SystemSettings, ConfigError> {
        self.rates.validate()?;
        Ok(SystemSettings {
            mission: self.mission,
            ..SystemSettings::for_period(self.rates.guidance_dt, self.rates.plant_dt)
        })
    }

    /// Validate and build the embeddable guidance system of this scenario (path, reference, input
    /// box, observer, law; settings from [`Scenario::system_settings`]), for a user's own loop: no
    /// plant, current or inner loop.
    pub fn build_guidance_system(&self) -> Result<GuidanceSystem, ConfigError> {
        self.validate()?;
        let (path, initial_zeta) = self.path.build()?;
        GuidanceSystem::new(GuidanceSystemParts {
            path,
            initial_zeta,
            reference: self.reference,
            input_box: self.input_box,
            observer: self.build_observer()?,
            guidance: self.build_guidance()?,
            settings: self.system_settings()?,
        })
    }

    /// The `[guidance.lnmpc]` settings the LNMPC is built with: as given, with the smooth
    /// formulation's command rate limit filled in from the (unperturbed) vehicle when it is not set
    /// — its full-thrust accelerations from rest, `τ_X,max/m11`, `τ_N,max/m33` (`docs/solver.md`).
    /// A replay of the law's problems must use these, not the section as written.
    pub fn lnmpc_settings(&self) -> Result<crate::solver::LnmpcSettings, ConfigError> {
        let mut lnmpc = self.guidance.lnmpc.clone();
        if lnmpc.input_rate_limit.is_none() {
            let v = self.vehicle.params()?;
            lnmpc.input_rate_limit = Some([v.surge_force_max / v.m11, v.yaw_torque_max / v.m33]);
        }
        Ok(lnmpc)
    }

    /// Validate and assemble the closed loop.
    pub fn build(&self) -> Result<Simulation, ConfigError> {
        Simulation::new(self.parts()?)
    }

    /// Validate and build the parts of the closed loop without assembling them, so a caller can wrap
    /// or replace a component (e.g. with [`crate::fault`] wrappers) before [`Simulation::new`].
    pub fn parts(&self) -> Result<SimulationParts, ConfigError> {
        self.validate()?;
        let plant = Plant::new(self.plant_params()?)?;
        let current = self.current.build(self.seed)?;
        let (path, zeta0) = self.path.build()?;
        let psi0 = self.initial.psi_deg.to_radians();
        // Initial velocity is given over ground; the plant integrates velocity relative to the water.
        let c0 = crate::math::ned_to_body(psi0, current.sample(0.0).ned.velocity);
        let initial = PlantState {
            eta: [self.initial.x, self.initial.y, crate::math::ssa(psi0)],
            nu_r: [
                self.initial.u - c0[0],
                self.initial.v - c0[1],
                self.initial.r,
            ],
        };
        Ok(SimulationParts {
            plant,
            current,
            path,
            guidance: self.build_guidance()?,
            inner: self.build_inner_loop()?,
            observer: self.build_observer()?,
            reference: self.reference,
            input_box: self.input_box,
            rates: self.rates,
            initial,
            initial_zeta: zeta0,
            mission: self.mission,
            sensors: self.sensors.enabled.then(|| self.sensors.models()),
            sensor_seed: self.seed,
        })
    }
}

/// A physically doubtful but runnable setting, found by [`Scenario::warnings`].
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ScenarioWarning {
    /// Dotted path of the field the warning is about.
    pub field: String,
    /// What is doubtful, with the numbers that show it.
    pub message: String,
}

impl std::fmt::Display for ScenarioWarning {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}: {}", self.field, self.message)
    }
}

/// Largest |curvature| (1/m) of a path, sampled at 4000 points over one period or the waypoint
/// domain (`None` for an unbounded path such as a line, whose curvature is 0).
fn max_curvature(path: &dyn Path) -> Option<f64> {
    let (lo, hi) = path.domain();
    if !(lo.is_finite() && hi.is_finite()) {
        return None;
    }
    const N: usize = 4000;
    Some(
        (0..=N)
            .map(|k| {
                path.eval(lo + (hi - lo) * k as f64 / N as f64)
                    .curvature()
                    .abs()
            })
            .filter(|k| k.is_finite())
            .fold(0.0, f64::max),
    )
}

impl Scenario {
    /// Settings that are valid but physically doubtful (the run goes ahead; `vrpg check-config` and
    /// `vrpg run` print these): a current at least as fast as the largest surge-speed reference
    /// `input_box.u_max` (the vehicle cannot make headway against it); a path speed `U_d` above `u_max`
    /// (the reference outruns the vehicle); a path whose curvature exceeds `r_max/U_d`, i.e. a radius
    /// below the turning radius `U_d/r_max` the yaw-rate bound allows (the vehicle cannot stay on it);
    /// a fillet radius below that turning radius; a linear damping whose symmetric part is not
    /// positive definite (bounded only by the quadratic terms). Call after [`Scenario::validate`];
    /// parts that do not build are skipped (validation reports them).
    pub fn warnings(&self) -> Vec<ScenarioWarning> {
        let mut w = Vec::new();
        let mut warn = |field: &str, message: String| {
            w.push(ScenarioWarning {
                field: field.into(),
                message,
            })
        };
        let u_max = self.input_box.u_max;
        let ud = self.reference.ud;
        let current_max = match &self.current {
            CurrentConfig::None => 0.0,
            CurrentConfig::Constant { speed, .. } | CurrentConfig::Sinusoidal { speed, .. } => {
                *speed
            }
            CurrentConfig::GaussMarkov {
                speed, speed_max, ..
            } => speed_max.unwrap_or((2.0 * speed).min(MAX_CURRENT_SPEED)),
        };
        if current_max > 0.0 && current_max >= u_max {
            warn(
                "current.speed",
                format!(
                    "the current reaches {current_max} m/s, at least the largest surge-speed reference \
                     input_box.u_max = {u_max} m/s: the vehicle cannot make headway against it"
                ),
            );
        }
        if ud > u_max {
            warn(
                "reference.ud",
                format!(
                    "U_d = {ud} m/s is above input_box.u_max = {u_max} m/s: the reference point outruns \
                     the vehicle and the along-track error grows"
                ),
            );
        }
        let r_cap = self.input_box.r_max.abs().min(self.input_box.r_min.abs());
        let turn = if r_cap > 0.0 {
            ud / r_cap
        } else {
            f64::INFINITY
        };
        if let PathConfig::Polyline { fillet_radius, .. } = &self.path {
            if *fillet_radius < turn {
                warn(
                    "path.fillet_radius",
                    format!(
                        "{fillet_radius} m is below the turning radius U_d/r_max = {ud}/{r_cap} = {turn:.3} m: \
                         the vehicle cannot follow the fillets at U_d"
                    ),
                );
            }
        } else if let Ok((path, _)) = self.path.build() {
            if let Some(k) = max_curvature(path.as_ref()) {
                if k * ud > r_cap {
                    warn(
                        "path",
                        format!(
                            "the path's curvature reaches {k:.4} 1/m (radius {:.3} m), above r_max/U_d = \
                             {r_cap}/{ud} = {:.4} 1/m: the yaw-rate bound cannot turn the vehicle that tightly at U_d",
                            1.0 / k,
                            r_cap / ud
                        ),
                    );
                }
            }
        }
        if let Ok(p) = self.vehicle.params() {
            if !p.linear_damping_is_dissipative() {
                let c = 0.5 * (p.d23 + p.d32);
                warn(
                    "vehicle.d23",
                    format!(
                        "the symmetric part of the linear damping is not positive definite \
                         (d22*d33 - ((d23+d32)/2)^2 = {:.4e}): at low speed the linear terms feed energy into \
                         sway-yaw motion; the quadratic damping (y_vv = {}, n_rr = {}) bounds it",
                        p.d22 * p.d33 - c * c,
                        p.y_vv,
                        p.n_rr
                    ),
                );
            }
        }
        w
    }
}
