"""Type stubs of phorce's native module (PyO3). Arrays are float64 NumPy arrays."""

from os import PathLike
from typing import Any

import numpy as np
import numpy.typing as npt

__version__: str

ArrayLike = npt.ArrayLike
Vector = npt.NDArray[np.float64]
Matrix = npt.NDArray[np.float64]

class Model:
    """A robot from a URDF and its rigid-body algorithms (world-aligned Jacobians, linear rows
    first; gravity (0, 0, -9.81) m/s^2). Sizes and finiteness of every argument are checked:
    ``BadInputError`` with the message of ``phorce model --samples``."""

    @staticmethod
    def from_urdf(path: str | PathLike[str], ee_frame: str | None = None) -> Model:
        """Loads the URDF at ``path``; ``ee_frame`` is the default frame of ``fk`` and
        ``jacobian`` (default: the last frame in depth-first order)."""
    @staticmethod
    def from_urdf_string(xml: str, ee_frame: str | None = None, source_name: str = "<string>") -> Model:
        """Parses URDF text (``source_name`` names it in errors)."""
    @property
    def name(self) -> str: ...
    @property
    def nq(self) -> int: ...
    @property
    def nv(self) -> int: ...
    @property
    def joint_names(self) -> list[str]: ...
    @property
    def frame_names(self) -> list[str]: ...
    @property
    def ee_frame(self) -> str: ...
    @property
    def total_mass(self) -> float: ...
    @property
    def limits(self) -> Matrix:
        """Lower and upper joint limits, shape (2, nv) (+-inf where the URDF gives none)."""
    def fk(self, q: ArrayLike, frame: str | None = None) -> tuple[Vector, Matrix]:
        """Position (3,) [m] and rotation (3, 3) of ``frame`` in the world frame at ``q``."""
    def jacobian(self, q: ArrayLike, frame: str | None = None) -> Matrix:
        """The world-aligned frame Jacobian (6, nv), linear rows first."""
    def M(self, q: ArrayLike) -> Matrix:
        """The joint-space inertia matrix (nv, nv) (CRBA)."""
    def C(self, q: ArrayLike, qd: ArrayLike) -> Matrix:
        """The Coriolis matrix (nv, nv) with ``Mdot - 2C`` skew-symmetric."""
    def g(self, q: ArrayLike) -> Vector:
        """The gravity torque (nv,)."""
    def c(self, q: ArrayLike, qd: ArrayLike) -> Vector:
        """The velocity-product torque ``C(q, qd) qd`` (nv,)."""
    def nonlinear_effects(self, q: ArrayLike, qd: ArrayLike) -> Vector:
        """``C(q, qd) qd + g(q)`` (nv,) (MuJoCo's ``qfrc_bias``)."""
    def rnea(self, q: ArrayLike, qd: ArrayLike, qdd: ArrayLike) -> Vector:
        """Inverse dynamics ``M qdd + C qd + g`` (nv,)."""
    def aba(self, q: ArrayLike, qd: ArrayLike, tau: ArrayLike) -> Vector:
        """Forward dynamics ``M^-1 (tau - C qd - g)`` (nv,)."""
    def kinetic_energy(self, q: ArrayLike, qd: ArrayLike) -> float: ...
    def potential_energy(self, q: ArrayLike) -> float: ...

class Controller:
    """The unified force/impedance controller with energy tank (eq. (17)), sampled at
    ``rate_hz`` with zero-order hold. NaN/Inf in a measurement take the controller's safe
    path (see ``faults``, ``status``); a wrong shape raises ``BadInputError``."""

    def __init__(
        self,
        urdf: str | PathLike[str],
        ee_frame: str,
        *,
        flexible: str | PathLike[str] | None = None,
        variant: str = "unified",
        rate_hz: float = 1000.0,
        translational_stiffness: list[float] | None = None,
        rotational_stiffness: list[float] | None = None,
        damping_ratio: float | None = None,
        damping_diagonal: list[float] | None = None,
        kp: float | None = None,
        kd: float | None = None,
        ki: float | None = None,
        integral_limit: float | None = None,
        derivative_cutoff_hz: float | None = None,
        shaping: bool = True,
        d_max: float | None = None,
        phi_max: float | None = None,
        tank_lower: float | None = None,
        tank_upper: float | None = None,
        tank_initial: float | None = None,
        max_joint_speed: float | None = None,
    ) -> None: ...
    @staticmethod
    def from_scenario(
        scenario: str,
        *,
        urdf: str | PathLike[str] | None = None,
        ee_frame: str | None = None,
        flexible: str | PathLike[str] | None = None,
        variant: str | None = None,
    ) -> Controller:
        """The controller of a scenario file or shipped scenario, as the runner builds it."""
    def tick(
        self,
        q: ArrayLike,
        qd: ArrayLike,
        wrench: ArrayLike,
        *,
        theta: ArrayLike | None = None,
        theta_d: ArrayLike | None = None,
        out: Vector | None = None,
    ) -> Vector:
        """One tick: the motor torque (nv,) to hold for one period."""
    def replay(
        self,
        q: ArrayLike,
        qd: ArrayLike,
        wrench: ArrayLike,
        *,
        theta: ArrayLike | None = None,
        theta_d: ArrayLike | None = None,
    ) -> Matrix:
        """One tick per row, all in Rust: the torques (T, nv)."""
    def set_reference(
        self,
        position: ArrayLike | None = None,
        rotation: ArrayLike | None = None,
        wrench: ArrayLike | None = None,
        wrench_rate: ArrayLike | None = None,
    ) -> None:
        """Set-point position (3,) and rotation (3, 3), desired wrench F_d (6,) and its rate."""
    def reset(self) -> None: ...
    @property
    def tank_energy(self) -> float: ...
    @property
    def nv(self) -> int: ...
    @property
    def period(self) -> float: ...
    @property
    def variant(self) -> str: ...
    @property
    def flexible(self) -> bool: ...
    @property
    def ticks(self) -> int: ...
    @property
    def damping(self) -> Matrix: ...
    @property
    def status(self) -> dict[str, Any]:
        """The last tick's report (pose, twist, force error, tank, alpha/beta/gamma, rho...)."""
    @property
    def books(self) -> dict[str, float] | None:
        """The tank's ledger [J], ``None`` without a tank."""
    @property
    def faults(self) -> dict[str, int]: ...

class Schedule:
    """The runner's phase schedule: set-point and desired wrench over time."""

    def __init__(
        self,
        phases: list[dict[str, Any]],
        start: ArrayLike,
        desired_force: ArrayLike,
        force_ramp: float = 0.0,
    ) -> None: ...
    @staticmethod
    def from_scenario(scenario: str, start: ArrayLike) -> Schedule: ...
    @property
    def duration(self) -> float: ...
    @property
    def names(self) -> list[str]: ...
    def span(self, i: int) -> tuple[float, float, bool]:
        """(start, end, force) of phase i."""
    def at(self, t: float) -> dict[str, Any]:
        """phase, setpoint (3,), force, wrench (6,), wrench_rate (6,) at time t."""
    def setpoint(self, t: float) -> Vector: ...

PANDA_URDF: str

def run_json(
    scenario: str, out: str | None = None, plots: bool = True
) -> tuple[str, list[str], list[str], Matrix]: ...
def audit_json(scenario: str, out: str, cases: int = 256, seed: int = 0x5EED) -> tuple[bool, str]: ...
def scenario_names() -> list[str]: ...
def sweep_plan(file: str | PathLike[str]) -> str: ...
def sweep_open(plan_json: str, out: str | PathLike[str]) -> tuple[str, list[int]]: ...
def sweep_batch(
    plan_json: str, indices: list[int], jobs: int = 1, store: str | PathLike[str] | None = None
) -> list[str]: ...
def sweep_store(plan_json: str, dir: str | PathLike[str], records: list[str]) -> None: ...
def sweep_finish(plan_json: str, dir: str | PathLike[str], sweep_file: str) -> tuple[int, int, int, str]: ...
