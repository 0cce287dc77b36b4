"""Type stubs of the extension module ``vrp_guidance._core`` (Rust, pyo3). The documented API is the package
``vrp_guidance``; units are SI (m, s, rad, N, N·m), frame NED."""

from typing import Any, Dict, List, Optional, Sequence, Tuple

CSV_COLUMNS: List[str]
"""The time-series columns of ``timeseries.csv``, in order (``docs/outputs.md``)."""
__version__: str

class Scenario:
    """A validated scenario: the schema of the TOML scenario files (``vrpg show PRESET`` prints it commented).

    Equality compares every field; pickling goes through the TOML text."""

    def __init__(self, toml: Optional[str] = None) -> None:
        """From TOML text (as :meth:`from_toml`), or the default scenario."""
    @staticmethod
    def preset(name: str) -> "Scenario":
        """A built-in preset (``vrp_guidance.presets()``); ``ValueError`` for an unknown name."""
    @staticmethod
    def from_toml(text: str, origin: str = "<string>") -> "Scenario":
        """Parse and validate TOML text. ``ValueError`` with the CLI's one-line message, prefixed by
        ``origin`` as the CLI prefixes the file name: ``ORIGIN: line L, column C: …`` or
        ``ORIGIN: FIELD = VALUE is out of range: ALLOWED (UNIT)``."""
    @staticmethod
    def load(spec: str) -> "Scenario":
        """A preset name or a TOML file path, as ``vrpg run SCENARIO`` takes it (``OSError`` for an
        unreadable file)."""
    @staticmethod
    def from_dict(d: Dict[str, Any], origin: str = "<dict>") -> "Scenario":
        """A nested dict of the file's sections and keys (``None`` values are left out: defaults),
        validated as a file is."""
    def to_toml(self) -> str:
        """The scenario as TOML text (``from_toml`` gives an equal scenario back)."""
    def to_dict(self) -> Dict[str, Any]:
        """The scenario as a nested dict (``from_dict`` gives an equal scenario back)."""
    def with_field(self, field: str, value: Any) -> "Scenario":
        """A copy with the dotted field set (``"current.speed"``, ``"guidance.law"``, ``"seed"``),
        validated; the ``ValueError`` names the field and the value."""
    def resolved(self) -> "Scenario":
        """The scenario with the vehicle's coefficients written out (``vehicle.preset = "custom"``)."""
    def vehicle_params(self) -> Dict[str, Any]:
        """The plant's coefficients: ``mass`` (kg), ``m11``, ``m22`` (kg), ``m33`` (kg·m²), ``m23``
        (kg·m), linear damping ``d11``, ``d22`` (N·s/m), ``d23``, ``d32`` (N·s), ``d33`` (N·m·s),
        quadratic ``x_uu``, ``y_vv``, ``n_rr``, actuator limits ``surge_force_max``,
        ``surge_force_reverse_max`` (N), ``yaw_torque_max`` (N·m)."""
    def warnings(self) -> List[str]:
        """Physically doubtful settings (the CLI's warnings)."""
    @property
    def name(self) -> str:
        """Run name."""
    @property
    def duration(self) -> float:
        """Simulated duration (s)."""
    @property
    def seed(self) -> int:
        """Seed of every random element."""

class Job:
    """One campaign job: dotted-field overrides applied to a base scenario (validated on creation)."""

    def __init__(self, base: Scenario, overrides: Sequence[Tuple[str, Any]] = ...) -> None: ...
    @property
    def overrides(self) -> List[Tuple[str, Any]]:
        """``[(field, value), …]`` in grid-axis order."""
    @property
    def scenario(self) -> Scenario:
        """The scenario the job runs."""

class GuidanceSystem:
    """The embeddable guidance chain of a scenario (``docs/guidance-system.md``): ζ and Eq. (8), the VRP
    errors, the sideslip observer, the law and its fallback, the handling of bad, late and missing data."""

    def __init__(self, scenario: Scenario) -> None: ...
    def step(
        self,
        t: float,
        pose: Tuple[float, float, float],
        velocity: Optional[Tuple[float, float]] = None,
        yaw_rate: Optional[float] = None,
    ) -> Tuple[float, float, Dict[str, Any]]:
        """One measurement: time ``t`` (s), ``pose = (x, y, psi)`` (m North, m East, rad), optional ground
        velocity ``(u, v)`` in body axes (m/s) and ``yaw_rate`` r (rad/s). Returns ``(u_ref (m/s),
        r_ref (rad/s), report)``; the report keys are those of ``StepReport`` (``measurement``:
        ``"accepted" | "missing" | "rejected"``, ``rejection``, ``law_ran``, ``dt`` (s), ``safe_command``,
        ``zeta``, ``x_d``, ``y_d``, ``x_e``, ``y_e`` (m), ``psi_e``, ``gamma_d``, ``beta_hat`` (rad),
        ``nu``, ``velocity_source``, the law's ``iterations``, ``status``, ``cost``, ``clf_active``,
        ``fallback``, ``beta_law``, ``solve_time_us`` and the observer's ``s_eps``, ``s_beta``,
        ``lambda``). ``RuntimeError`` only when a component produced a non-finite value."""
    def hold(self, now: float) -> Tuple[float, float, Dict[str, Any]]:
        """No measurement at ``now`` (s): the last command held, or the safe command once stale."""
    def reset(self) -> None: ...
    @property
    def zeta(self) -> float:
        """Path parameter ζ (Eq. 8)."""
    @property
    def nominal_period(self) -> float:
        """The period δ (s) the law and the observer are designed for."""

class InnerLoop:
    """The inner loop of a scenario (``inner_loop`` section) with the vehicle's actuator limits."""

    def __init__(self, scenario: Scenario) -> None: ...
    def step(
        self, t: float, nu: Tuple[float, float, float], u_ref: float, r_ref: float
    ) -> Tuple[float, float]:
        """One step at ``t`` (s) with the ground velocity ``nu = (u, v, r)`` (m/s, m/s, rad/s): the
        commanded ``(tau_x (N), tau_n (N·m))`` before the plant's actuator saturation."""
    def reset(self) -> None: ...
    @property
    def dt(self) -> float:
        """Its period, ``rates.inner_dt`` (s)."""

class PositionFilter:
    """The navigation filter (``docs/sensors.md``, "Navigation filter"): the horizontal position by dead
    reckoning on the measured ground velocity, each position fix blended in by a Kalman gain at the time
    it was taken."""

    def __init__(
        self,
        fix_sigma: float,
        velocity_sigma: float,
        heading_sigma: float,
        velocity_period: float,
        history_len: int = 16,
    ) -> None:
        """Fix noise ``fix_sigma`` (m per axis), ground-velocity noise ``velocity_sigma`` (m/s per axis)
        per sample of period ``velocity_period`` (s), heading noise ``heading_sigma`` (rad);
        ``history_len`` past propagation times kept for late fixes. ``ValueError`` names a bad field."""
    @staticmethod
    def from_scenario(scenario: Scenario) -> PositionFilter:
        """The filter ``[sensors] navigation = "kalman"`` runs for the scenario's sensor channels."""
    def propagate(self, t: float, velocity_ned: Tuple[float, float]) -> None:
        """Dead-reckon to ``t`` (s), where the NED ground velocity is ``velocity_ned`` (m/s). ``ValueError``
        for a value that is not finite (the state is left as it was)."""
    def correct(self, t_fix: float, z: Tuple[float, float]) -> None:
        """Blend in the fix ``z = (x, y)`` (m, NED) taken at ``t_fix`` (s)."""
    def estimate(self) -> Optional[Tuple[float, float]]:
        """``(x, y)`` (m) at the newest propagation time; ``None`` before the first fix."""
    def estimate_at(self, t: float) -> Optional[Tuple[float, float]]:
        """The estimate extrapolated to ``t`` (s) on the newest velocity."""
    def variance(self) -> Optional[float]:
        """The estimate's variance per axis (m²)."""
    def reset(self) -> None: ...

class HeadingFilter:
    """The gyro-aided heading filter (``docs/sensors.md``, "Navigation filter"): a rate gyro integrated,
    a compass blended in, the gyro's constant bias estimated."""

    def __init__(
        self, heading_sigma: float, rate_sigma: float, rate_period: float, initial_bias_sigma: float = 0.01
    ) -> None:
        """Compass noise ``heading_sigma`` (rad), gyro noise ``rate_sigma`` (rad/s) per sample of period
        ``rate_period`` (s), the bias within ``initial_bias_sigma`` (rad/s) of zero."""
    @staticmethod
    def from_scenario(scenario: Scenario) -> HeadingFilter:
        """The filter ``[sensors] navigation = "kalman"`` runs for the scenario's sensor channels."""
    def propagate(self, t: float, rate: float) -> None:
        """Integrate the gyro to ``t`` (s), where it reads ``rate`` (rad/s)."""
    def correct(self, t: float, psi: float) -> None:
        """Blend in the compass heading ``psi`` (rad) read at ``t`` (s)."""
    def estimate(self) -> Optional[float]: ...
    def estimate_at(self, t: float) -> Optional[float]: ...
    def bias(self) -> Optional[float]: ...
    def variance(self) -> Optional[float]: ...
    def reset(self) -> None: ...

def presets() -> List[str]: ...
def preset_descriptions() -> List[Tuple[str, str]]: ...
def components() -> Dict[str, Dict[str, str]]: ...
def run(
    scenario: Scenario,
    guidance: Optional[str] = None,
    inner_loop: Optional[str] = None,
    observer: Optional[str] = None,
    vehicle: Optional[str] = None,
    duration: Optional[float] = None,
    seed: Optional[int] = None,
    allow_large: bool = False,
) -> Tuple[Scenario, List[str], List[bytearray], Dict[str, Any], List[bytearray]]: ...
def solve_ocp_document(input: Dict[str, Any]) -> Dict[str, Any]: ...
def grid(base: Scenario, axes: Sequence[Tuple[str, Sequence[Any]]]) -> List[Job]: ...
def run_job(job: Job) -> Dict[str, Any]: ...
def run_jobs(jobs: Sequence[Job], threads: int) -> List[Dict[str, Any]]: ...
