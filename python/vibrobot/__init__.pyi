"""Type stubs of the vibrobot package (see ``vibrobot/__init__.py`` for the documentation)."""

from typing import Any, Dict, List, Mapping, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

__version__: str
MEASUREMENTS: Tuple[str, ...]
METHODS: Tuple[str, ...]

def models() -> List[Tuple[str, str]]:
    """The robots of the library: ``(name, summary)``, the default (``paper``) first."""

def trajectory_columns(model: Optional[str] = None) -> List[Tuple[str, str, str, str]]:
    """The robot's trajectory columns: ``(name, meaning, unit, kind)``, as trajectory.csv."""

GridSpec = Mapping[str, Union[Sequence[float], npt.NDArray[np.float64], float]]

class ParameterError(ValueError):
    """A parameter or option that cannot be used."""

    field: str
    """The parameter's key or the option's keyword."""

class SimulationError(RuntimeError):
    """A run that could not finish (Zeno behaviour, step-size underflow, step limit)."""

class Params:
    """A robot's parameters, validated, in SI units (defaults: the paper's input data; the
    two-sided robot adds the rear stop's ``delta2``, ``ratio2``, ``c2``, ``mu2``)."""

    SPECS: Dict[str, Tuple[str, float, str, str]]
    """The paper's robot's table: ``{key: (meaning, default, unit, allowed values)}``."""
    @property
    def model(self) -> str:
        """The robot's name (``"paper"``, ``"two-sided"``)."""
    @property
    def specs(self) -> Dict[str, Tuple[str, float, str, str]]:
        """This robot's table: ``{key: (meaning, default, unit, allowed values)}``."""
    m: float
    """Exciting (inner) body mass, kg. Default 0.25."""
    M: float
    """Platform mass (without the inner body), kg. Default 5.5."""
    c: float
    """Main spring stiffness, N/m. Default 100."""
    c1: float
    """Restricting spring stiffness, N/m. Default 3000."""
    mu: float
    """Viscous damping of the main spring, N·s/m. Default 0."""
    mu1: float
    """Viscous damping of the restricting spring, N·s/m. Default 0."""
    delta: float
    """Clearance (free length of the main spring), m. Default 0.04."""
    ratio: float
    """Fraction of delta at which the restricting spring engages, in (0, 1]. Default 0.85."""
    F: float
    """Excitation amplitude, N. Default 100."""
    omega: float
    """Excitation circular frequency, rad/s. Default 30."""
    xi: float
    """Excitation initial phase, rad. Default 0."""
    f1: float
    """Friction coefficient platform–ground. Default 0.17."""
    f2: float
    """Friction coefficient body–platform. Default 0.17."""
    g: float
    """Gravitational acceleration, m/s². Default 9.81."""
    x1_0: float
    """Initial body position, m. Default 0."""
    v1_0: float
    """Initial body velocity, m/s. Default 0."""
    x2_0: float
    """Initial platform position, m. Default 0."""
    v2_0: float
    """Initial platform velocity, m/s. Default 0."""
    delta2: float
    """Rear clearance (behind the body), m; two-sided only. Default 0.04."""
    ratio2: float
    """Fraction of delta2 at which the rear restricting spring engages, in (0, 1]; two-sided
    only. Default 0.85."""
    c2: float
    """Rear restricting spring stiffness, N/m; two-sided only. Default 3000."""
    mu2: float
    """Viscous damping of the rear restricting spring, N·s/m; two-sided only. Default 0."""
    t_end: float
    """Simulated time, s. Default 5."""
    def __init__(self, model: Optional[str] = None, **values: float) -> None: ...
    def to_dict(self) -> Dict[str, float]: ...
    def replace(self, **values: float) -> "Params": ...
    @staticmethod
    def describe(model: Optional[str] = None) -> str:
        """The table of ``vibrobot params --model NAME`` (on an instance: its robot's)."""

class Run:
    """One run: the measurements as attributes, the trajectory as numpy arrays (the two-mass
    robots' columns are typed here; every robot's are attributes, ``vibrobot.trajectory_columns``
    lists them)."""

    params: Params
    model: str
    columns: Tuple[str, ...]
    t: npt.NDArray[np.float64]
    x1: npt.NDArray[np.float64]
    v1: npt.NDArray[np.float64]
    x2: npt.NDArray[np.float64]
    v2: npt.NDArray[np.float64]
    u: npt.NDArray[np.float64]
    drive_force: npt.NDArray[np.float64]
    spring_force: npt.NDArray[np.float64]
    body_friction: npt.NDArray[np.float64]
    ground_friction: npt.NDArray[np.float64]
    mode: npt.NDArray[np.str_]
    event: npt.NDArray[np.bool_]
    t_end: float
    x1_end: float
    v1_end: float
    x2_end: float
    v2_end: float
    mean_speed: float
    steady_speed: float
    steady_periods: int
    impacts: int
    segments: int
    min_rel_disp: float
    max_rel_disp: float
    stick_fraction: float
    drive_work: float
    friction_loss: float
    damping_loss: float
    energy_residual: float
    input_energy: float
    copper_loss: float
    drive_efficiency: float
    method: str
    steps: int
    rejected_steps: int
    def summary(self) -> Dict[str, Any]: ...
    def to_pandas(self, columns: Union[None, str, Sequence[str]] = None) -> Any: ...

def simulate(
    params: Optional[Params] = None,
    *,
    method: str = "event",
    rtol: Optional[float] = None,
    dt: Optional[float] = None,
    max_steps: Optional[int] = None,
    steady_periods: Optional[int] = None,
    record: bool = True,
    spacing: Optional[float] = None,
    schedule: Optional[Sequence[Mapping[str, Any]]] = None,
    model: Optional[str] = None,
    **values: float,
) -> Run: ...
def sweep(
    grid: GridSpec,
    params: Optional[Params] = None,
    *,
    steady_periods: Optional[int] = None,
    threads: Optional[int] = None,
    force: bool = False,
    model: Optional[str] = None,
    **fixed: float,
) -> Any:
    """A pandas DataFrame with the columns of ``vibrobot sweep``'s CSV."""

def grid_size(grid: GridSpec, *, model: Optional[str] = None) -> int: ...

class Optimum:
    """The outcome of :func:`optimize`: the best point found and how the search got there."""

    best: Dict[str, float]
    objective: float
    objective_name: str
    sense: str
    feasible: bool
    violation: float
    measurements: Optional[Dict[str, Any]]
    constraints: List[Dict[str, Any]]
    simulations: int
    failed_simulations: int
    local_runs: int
    seed: int
    params: Params
    @property
    def history(self) -> Any:
        """A pandas DataFrame with the columns of ``history.csv``."""
    def summary(self) -> Dict[str, Any]: ...

def optimize(
    vary: Mapping[str, Tuple[float, float]],
    params: Optional[Params] = None,
    *,
    objective: str = "steady_speed",
    sense: Optional[str] = None,
    constraints: Union[str, Sequence[str]] = (),
    budget: int = 1000,
    seed: int = 1,
    steady_periods: Optional[int] = None,
    threads: Optional[int] = None,
    model: Optional[str] = None,
    **fixed: float,
) -> Optimum: ...

class Drive:
    """The outcome of :func:`control`: the drive ``(F, omega)`` chosen for the target speed."""

    F: float
    omega: float
    target_speed: float
    predicted_speed: float
    achieved_speed: float
    relative_error: float
    mean_power: float
    prefer: str
    verifying_simulations: int
    map: Dict[str, Any]
    params: Params
    @property
    def speed_map(self) -> Any:
        """A pandas DataFrame: F, omega, steady_speed, mean_power."""
    def summary(self) -> Dict[str, Any]: ...

def control(
    target_speed: float,
    params: Optional[Params] = None,
    *,
    vary: Optional[Mapping[str, Tuple[float, float]]] = None,
    points: int = 41,
    prefer: str = "min-force",
    tolerance: float = 0.05,
    steady_periods: Optional[int] = None,
    threads: Optional[int] = None,
    model: Optional[str] = None,
    **fixed: float,
) -> Drive: ...

def orbit(
    params: Optional[Params] = None,
    *,
    model: Optional[str] = None,
    max_period: int = 8,
    transient_periods: int = 200,
    jacobian: str = "finite-differences",
    **fixed: float,
) -> Dict[str, Any]:
    """The periodic orbit, as ``vibrobot orbit --json``: period_multiple, multipliers, stable,
    spectral_radius, steady_speed, advance_per_period, impacts_per_period, events_per_period,
    start, fixed_point, period, newton_iterations, residual, jacobian."""

def bifurcate(
    key: str,
    values: Union[Sequence[float], npt.NDArray[np.float64]],
    params: Optional[Params] = None,
    *,
    model: Optional[str] = None,
    transient_periods: int = 200,
    record_periods: int = 50,
    direction: str = "independent",
    threads: Optional[int] = None,
    **fixed: float,
) -> Any:
    """The orbit diagram: a pandas DataFrame with the columns of ``vibrobot bifurcate``'s CSV."""

def continue_orbit(
    key: str,
    start: float,
    stop: float,
    params: Optional[Params] = None,
    *,
    model: Optional[str] = None,
    max_period: int = 8,
    transient_periods: int = 200,
    **fixed: float,
) -> Dict[str, Any]:
    """The followed orbit: points and bifurcations (pandas DataFrames), period_multiple, ended,
    start (the orbit's report)."""

def basins(
    grid: GridSpec,
    params: Optional[Params] = None,
    *,
    model: Optional[str] = None,
    transient_periods: int = 200,
    max_period: int = 8,
    threads: Optional[int] = None,
    **fixed: float,
) -> Dict[str, Any]:
    """The basin map: cells and attractors (pandas DataFrames), as ``vibrobot basins``."""
