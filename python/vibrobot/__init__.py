"""Simulate vibration-driven vibro-impact mobile robots: the two-mass robot of Korendiy (2018).

The same simulator as the ``vibrobot`` command line, called from Python::

    import numpy as np
    import vibrobot

    run = vibrobot.simulate(omega=50, F=300, t_end=5)
    run.mean_speed, run.impacts          # the measurements of ``vibrobot simulate --json``
    run.t, run.x2                        # the trajectory as numpy arrays

    table = vibrobot.sweep(grid={"omega": np.linspace(10, 60, 51)}, F=100)
    # a pandas DataFrame with the columns of ``vibrobot sweep``'s CSV

    best = vibrobot.optimize({"F": (0, 300), "omega": (1, 120)},
                             constraints=["max_rel_disp<=0.1"], budget=400)
    best.best, best.objective, best.history   # as ``vibrobot optimize --json`` and history.csv

    drive = vibrobot.control(0.05)            # the (F, omega) for 0.05 m/s, as ``vibrobot control``
    drive.F, drive.omega, drive.achieved_speed, drive.speed_map

    vibrobot.orbit(F=10, omega=25)            # the periodic orbit, as ``vibrobot orbit --json``
    vibrobot.bifurcate("omega", np.linspace(20, 40, 101), F=10)   # an orbit diagram (DataFrame)
    vibrobot.continue_orbit("omega", 25, 30, F=10)    # the branch and its bifurcations
    vibrobot.basins({"x1_0": np.linspace(-0.03, 0.03, 21), "v1_0": np.linspace(-1, 1, 21)})

Every call works on any robot of the library, chosen by name as with the command line's
``--model NAME``: :func:`models` lists them (``paper``, the default, and ``two-sided``, the
paper's robot with a rear stop), and ``model="two-sided"`` picks one::

    run = vibrobot.simulate(model="two-sided", c2=500, omega=50)
    p = vibrobot.Params(model="two-sided", c2=500)   # a Params knows its robot: p.model
    vibrobot.sweep({"c2": [0, 500, 3000]}, model="two-sided")

Parameters are keyword arguments with the keys of ``vibrobot params --model NAME`` (for
``paper``: ``m M c c1 mu mu1 delta ratio F omega xi f1 f2 g x1_0 v1_0 x2_0 v2_0 t_end``;
``two-sided`` adds ``delta2 ratio2 c2 mu2``), in SI units; :class:`Params` lists them with
their defaults and units (``Params.describe(model=...)``). Bad input raises
:class:`ParameterError` (a ``ValueError``) whose ``field`` names the parameter or option (an
unknown robot: ``model``); a run that cannot finish raises :class:`SimulationError`.
"""

from __future__ import annotations

import difflib
import functools
import inspect
import math
from typing import Any, Dict, Iterable, List, Mapping, Optional, Sequence, Tuple, Union

import numpy as np

from . import _core
from ._core import ParameterError, SimulationError

__version__ = _core.__version__

__all__ = [
    "Drive",
    "Optimum",
    "Params",
    "ParameterError",
    "Run",
    "SimulationError",
    "simulate",
    "sweep",
    "optimize",
    "control",
    "orbit",
    "bifurcate",
    "continue_orbit",
    "basins",
    "models",
    "trajectory_columns",
    "MEASUREMENTS",
    "METHODS",
    "grid_size",
]

_COUNTS = frozenset(_core.count_fields())
#: Names of the measurements of a run, in the order of ``vibrobot simulate --json`` (the
#: core's table; every robot has the same measurements).
MEASUREMENTS: Tuple[str, ...] = tuple(name for name, _, _ in _core.measurement_specs())
#: Names of the integration methods of :func:`simulate`'s ``method``, the reference first.
METHODS: Tuple[str, ...] = tuple(_core.methods())
#: The robot used where none is named: the first of :func:`models` (``paper``).
_DEFAULT_MODEL: str = _core.models()[0][0]


def models() -> List[Tuple[str, str]]:
    """The robots of the library, as ``vibrobot models``: ``(name, summary)`` pairs, the
    default robot (``paper``) first. A name is what ``model=`` takes everywhere."""
    return [(name, summary) for name, summary in _core.models()]


def _error(field: str, message: str) -> ParameterError:
    e = ParameterError(message)
    e.field = field
    return e


def _shown(value: Any) -> str:
    """``repr(value)`` for a message, cut short where it runs long (``10**400`` has 401
    digits)."""
    text = repr(value)
    return text if len(text) <= 40 else f"{text[:20]}... ({len(text)} characters)"


def _number(key: str, value: Any, what: str = "parameter") -> float:
    """``value`` as a float, or a ParameterError naming ``key`` (a ``what``: parameter or
    option)."""
    bad = _error(key, f"{what} `{key}` = {_shown(value)} is not a number")
    if isinstance(value, (bool, np.bool_)) or isinstance(value, (str, bytes)):
        raise bad
    try:
        return float(value)
    except (TypeError, ValueError, OverflowError):
        raise bad from None


class _Robot:
    """One robot's tables, from the core: its parameters (``specs``: ``{key: (meaning,
    default, unit, allowed values)}`` in table order; ``groups``: ``{key: group title}``) and
    its trajectory columns (``columns``: ``(name, meaning, unit, kind)`` in the order of
    ``trajectory.csv``)."""

    def __init__(self, name: str) -> None:
        table = _core.param_specs(name)
        self.name = name
        self.keys: Tuple[str, ...] = tuple(s[0] for s in table)
        self.specs: Dict[str, Tuple[str, float, str, str]] = {
            s[0]: (s[1], s[2], s[3], s[4]) for s in table
        }
        self.groups: Dict[str, str] = {s[0]: s[5] for s in table}
        self.columns: Tuple[Tuple[str, str, str, str], ...] = tuple(_core.trajectory_columns(name))

    def defaults(self) -> Dict[str, float]:
        return {k: s[1] for k, s in self.specs.items()}


@functools.lru_cache(maxsize=None)
def _robot_named(name: str) -> _Robot:
    return _Robot(name)


def _robot(model: Any) -> _Robot:
    """The tables of the robot ``model`` (``None``: the default robot); a name that is no
    robot's raises ParameterError on ``model``."""
    if model is None:
        model = _DEFAULT_MODEL
    if not isinstance(model, str):
        names = ", ".join(name for name, _ in _core.models())
        raise _error("model", f"option `model` = {_shown(model)} is not allowed: expected a robot's name ({names})")
    return _robot_named(model)


def _robot_for(model: Any, params: Optional["Params"]) -> _Robot:
    """The robot of a call: ``model`` if given, else that of ``params``, else the default; a
    ``model`` that is not ``params``' robot raises ParameterError on ``model``."""
    if params is not None and not isinstance(params, Params):
        raise TypeError(f"params must be a vibrobot.Params, not {type(params).__name__}")
    if model is None:
        return _robot(None if params is None else params.model)
    robot = _robot(model)
    if params is not None and params.model != robot.name:
        raise _error(
            "model",
            f"option `model` = {model!r} is not the robot of params (`{params.model}`): leave "
            f"model out, or give Params(model={model!r}, ...)",
        )
    return robot


def _unknown(robot: _Robot, key: str, options: Sequence[str] = ()) -> ParameterError:
    """The ParameterError for ``key``, which is no parameter of ``robot``: it names the
    robots that have the key, else the parameter or option (of ``options``) the key is
    closest to, else lists the robot's parameters and the options."""
    others = [
        name for name, _ in _core.models() if name != robot.name and key in _robot(name).specs
    ]
    head = f"unknown parameter `{key}` for the robot `{robot.name}`"
    if others:
        which = " and ".join(f"`{o}` (model={o!r})" for o in others)
        return _error(key, f"{head}: it is a parameter of the robot {which}; the parameters of `{robot.name}`: {', '.join(robot.keys)}")
    close = difflib.get_close_matches(key, [*robot.keys, *options], n=1, cutoff=0.7)
    if close:
        what = "option" if close[0] in options else "parameter"
        return _error(key, f"{head}: did you mean the {what} `{close[0]}`?")
    message = f"{head}; its parameters: {', '.join(robot.keys)}"
    listed = [o for o in options if o != "params"]
    if listed:
        message += f"; options: {', '.join(listed)}"
    return _error(key, message)


def _checked(robot: _Robot, key: str, value: Any) -> float:
    """``value`` of the parameter ``key`` of ``robot``, checked against its domain, or a
    ParameterError naming the key."""
    if key not in robot.specs:
        raise _unknown(robot, key)
    return _core.check_param(robot.name, key, _number(key, value))


def _number_text(v: float) -> str:
    """``v`` as the command line prints a number (``3000``, ``0.04``)."""
    return str(int(v)) if v.is_integer() and abs(v) < 1e16 else repr(v)


class _TableMethod:
    """A method that works on the class (with ``model=``, default: the paper's robot) and on
    an instance (default: that instance's robot): ``Params.describe()``,
    ``p.describe()``."""

    def __init__(self, function: Any) -> None:
        self.function = function
        functools.update_wrapper(self, function)

    def __get__(self, instance: Any, owner: Any) -> Any:
        default = None if instance is None else instance.model

        @functools.wraps(self.function)
        def bound(model: Optional[str] = None) -> Any:
            return self.function(default if model is None else model)

        return bound


class Params:
    """A robot's parameters, validated, in SI units.

    ``Params()`` holds the paper's input data for the paper's robot; ``Params(model="two-sided")``
    the defaults of another robot of :func:`models` (``two-sided``: the paper's data and a rear
    stop ``delta2 = 0.04 m``, ``ratio2 = 0.85``, ``c2 = 3000 N/m``, ``mu2 = 0 N*s/m``). Keyword
    arguments override any key of ``vibrobot params --model NAME``. Every assignment is
    checked: a key the robot lacks or a value outside the parameter's domain raises
    :class:`ParameterError` naming the key (and the robot). ``model`` is the robot's name
    (fixed once made); ``specs`` its table; the repr shows the units, and the robot where it
    is not ``paper``. Two Params are equal when robot and values are.

    >>> p = Params(omega=50)
    >>> p.omega, p.F
    (50.0, 100.0)
    >>> Params(model="two-sided").c2
    3000.0
    """

    #: ``{key: (meaning, default, unit, allowed values)}`` for every parameter of the paper's
    #: robot, in table order (another robot's: ``Params(model=...).specs``).
    SPECS: Dict[str, Tuple[str, float, str, str]] = dict(_robot(None).specs)

    __slots__ = ("_values", "_robot")

    def __init__(self, model: Optional[str] = None, **values: float) -> None:
        robot = _robot(model)
        object.__setattr__(self, "_robot", robot)
        object.__setattr__(self, "_values", robot.defaults())
        for k, v in values.items():
            setattr(self, k, v)

    @property
    def model(self) -> str:
        """The robot's name, as :func:`models` lists it (``"paper"``, ``"two-sided"``)."""
        return self._robot.name

    @property
    def specs(self) -> Dict[str, Tuple[str, float, str, str]]:
        """``{key: (meaning, default, unit, allowed values)}`` for every parameter of this
        robot, in table order (``Params.SPECS`` for the paper's robot)."""
        return dict(self._robot.specs)

    def __getattr__(self, key: str) -> float:
        values = object.__getattribute__(self, "_values")
        if key in values:
            return values[key]
        robot = object.__getattribute__(self, "_robot")
        raise AttributeError(
            f"Params of the robot `{robot.name}` has no parameter `{key}`; known: {', '.join(robot.keys)}"
        )

    def __setattr__(self, key: str, value: float) -> None:
        if key == "model":
            raise AttributeError(
                f"a Params' robot is fixed (here `{self.model}`): make another, "
                f"Params(model=..., **p.to_dict())"
            )
        self._values[key] = _checked(self._robot, key, value)

    def __eq__(self, other: object) -> bool:
        return (
            isinstance(other, Params)
            and self.model == other.model
            and self._values == other._values
        )

    __hash__ = None  # type: ignore[assignment]  # mutable

    def __reduce__(self) -> Any:
        # Pickling and copying rebuild through the checks (the slots' default would call
        # __setattr__ with the slots' names).
        return (_params_from, (self.model, self.to_dict()))

    def __repr__(self) -> str:
        parts = [] if self.model == _DEFAULT_MODEL else [f"model={self.model!r}"]
        for k, (_, _, unit, _) in self._robot.specs.items():
            parts.append(f"{k}={self._values[k]!r}" + ("" if unit == "-" else f" {unit}"))
        return "Params(" + ", ".join(parts) + ")"

    def to_dict(self) -> Dict[str, float]:
        """Every parameter, ``{key: value}``, in the table's order (the robot is
        :attr:`model`)."""
        return dict(self._values)

    def replace(self, **values: float) -> "Params":
        """A copy, of the same robot, with ``values`` set."""
        if "model" in values:
            model = values.pop("model")
            if model != self.model:
                raise _error(
                    "model",
                    f"option `model` = {_shown(model)} is not allowed in replace(): the copy keeps "
                    f"the robot `{self.model}`; for another, Params(model=..., **p.to_dict())",
                )
        return Params(self.model, **{**self._values, **values})

    @_TableMethod
    def describe(model: Optional[str] = None) -> str:  # type: ignore[misc]
        """The table of ``vibrobot params --model NAME``, line for line: key, meaning,
        default, unit, grouped (bodies, springs and stops, drive, friction, initial state,
        run). ``Params.describe()`` lists the paper's robot, ``p.describe()`` the robot of
        ``p``, ``describe(model="two-sided")`` the one named."""
        robot = _robot(model)
        lines = [f"{'key':<8} {'meaning':<58} {'default':>9}  unit"]
        # The groups in the order they first appear in the table, each in table order.
        for group in dict.fromkeys(robot.groups.values()):
            for key, (meaning, default, unit, _) in robot.specs.items():
                if robot.groups[key] == group:
                    lines.append(f"{key:<8} {meaning:<58} {_number_text(default):>9}  {unit}")
        return "\n".join(lines)


def _params_from(model: str, values: Dict[str, float]) -> Params:
    """``Params(model, **values)`` (what unpickling calls)."""
    return Params(model, **values)


def trajectory_columns(model: Optional[str] = None) -> List[Tuple[str, str, str, str]]:
    """The columns of the robot ``model``'s trajectory (default: the paper's robot), in the
    order of ``trajectory.csv`` (``vibrobot simulate --out``): ``(name, meaning, unit, kind)``
    with kind ``time`` (``t``), ``value`` (a float64 array of :class:`Run`), ``mode`` (the
    mode code) or ``event`` (a mode switch)."""
    return list(_robot(model).columns)


def _options_of(function: Any) -> Tuple[str, ...]:
    """The keyword options of ``function`` (its named parameters)."""
    return tuple(
        name
        for name, p in inspect.signature(function).parameters.items()
        if p.kind is not inspect.Parameter.VAR_KEYWORD
    )


def _merge_params(
    robot: _Robot, params: Optional[Params], values: Mapping[str, Any], call: Any = None
) -> List[Tuple[str, float]]:
    """``params`` (or ``robot``'s defaults) overridden by ``values``, as ``(key, value)``
    pairs; each value checked and named. A key that is no parameter of ``robot`` is refused
    naming the robot, and the robot that has it or the parameter or the option of ``call``
    (the public function that takes them) it is closest to, as a misspelt option lands here.
    ``params`` is ``robot``'s (see :func:`_robot_for`)."""
    out: Dict[str, float] = robot.defaults() if params is None else params.to_dict()
    for k, v in values.items():
        if k not in robot.specs:
            raise _unknown(robot, k, () if call is None else _options_of(call))
        out[k] = _checked(robot, k, v)
    return list(out.items())


#: The largest count an option of the extension takes (a 64-bit size).
_MAX_COUNT = 2**63 - 1


def _count(name: str, value: Any, limit: int = _MAX_COUNT) -> int:
    """``value`` as a whole number in ``0..=limit``, or a ParameterError naming the option."""
    bad = _error(name, f"option `{name}` = {_shown(value)} is not allowed: expected a whole number from 0 to {limit}")
    if value is None or isinstance(value, (bool, np.bool_, str, bytes)):
        raise bad
    try:
        v = float(value)
    except (TypeError, ValueError, OverflowError):
        raise bad from None
    if not v.is_integer() or v < 0 or v > limit:
        raise bad
    return int(v) if v < 2**53 else int(value)


def _flag(name: str, value: Any) -> bool:
    """``value`` as a flag: ``True`` or ``False`` (numpy's too), or a ParameterError naming
    the option (a string such as ``"no"`` would otherwise count as true)."""
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    raise _error(name, f"option `{name}` = {value!r} is not allowed: expected True or False")


def _option(name: str, value: Any, kind: type, limit: int = _MAX_COUNT) -> Any:
    """An optional option: ``None``, a count (``kind`` int, at most ``limit``) or a number."""
    if value is None:
        return None
    if kind is int:
        return _count(name, value, limit)
    return _number(name, value, "option")


def _pandas(why: str):
    """The pandas module, or an ImportError saying ``why`` it is needed and how to get it
    (pandas is needed only for DataFrames)."""
    try:
        import pandas
    except ImportError as e:  # pragma: no cover - depends on the environment
        raise ImportError(f"{why}: pip install pandas") from e
    return pandas


def _number_or_none(v: Any) -> Any:
    """``v``, or ``None`` where it is a non-finite float (JSON has no such numbers)."""
    return None if isinstance(v, float) and not math.isfinite(v) else v


#: The columns :meth:`Run.to_pandas` gives by default: those it gave before the robots had
#: derived columns (the state of a two-mass robot, its mode and its events).
_STATE_COLUMNS = ("t", "x1", "v1", "x2", "v2", "mode", "event")


class Run:
    """One run: every measurement of ``vibrobot simulate --json`` as an attribute, and the
    recorded trajectory as numpy arrays.

    Every column of the robot's ``trajectory.csv`` (:func:`trajectory_columns`) is an
    attribute with one entry per sample: for the two-mass robots ``t`` (s), ``x1``, ``v1``,
    ``x2``, ``v2`` (body and platform position and velocity, m and m/s), ``u`` (x1 - x2, m),
    ``drive_force``, ``spring_force``, ``body_friction``, ``ground_friction`` (N), all
    float64; ``mode`` (the mode code ``ground/body/stop`` of each sample, str) and ``event``
    (bool: the sample is a mode switch). They are empty when the run was made with
    ``record=False``. ``columns`` names them in the order of ``trajectory.csv``; ``model`` is
    the robot's name and ``params`` its parameters. ``method``, ``steps`` and
    ``rejected_steps`` are the integrator's.
    """

    t: np.ndarray
    x1: np.ndarray
    v1: np.ndarray
    x2: np.ndarray
    v2: np.ndarray
    u: np.ndarray
    drive_force: np.ndarray
    spring_force: np.ndarray
    body_friction: np.ndarray
    ground_friction: np.ndarray
    mode: np.ndarray
    event: np.ndarray

    def __init__(self, fields: Dict[str, Any], trajectory: Optional[tuple], params: Params):
        self._fields = fields
        self.params = params
        self.model = params.model
        table = _robot(params.model).columns
        #: The trajectory's column names, in the order of ``trajectory.csv``.
        self.columns: Tuple[str, ...] = tuple(c[0] for c in table)
        mode_name = next(c[0] for c in table if c[3] == "mode")
        event_name = next(c[0] for c in table if c[3] == "event")
        if trajectory is None:
            for name, _, _, kind in table:
                if kind in ("time", "value"):
                    setattr(self, name, np.empty(0, dtype=np.float64))
            setattr(self, mode_name, np.empty(0, dtype=str))
            setattr(self, event_name, np.empty(0, dtype=bool))
        else:
            names, cols, modes, events = trajectory
            for name, col in zip(names, cols):
                setattr(self, name, np.frombuffer(col, dtype=np.float64))
            setattr(self, mode_name, np.asarray(modes, dtype=str))
            setattr(self, event_name, np.frombuffer(events, dtype=np.uint8).astype(bool))
        for k, v in fields.items():
            setattr(self, k, v)

    def summary(self) -> Dict[str, Any]:
        """The object ``vibrobot simulate --json`` prints: every measurement, then ``method``,
        ``steps``, ``rejected_steps``."""
        return dict(self._fields)

    def to_pandas(self, columns: Union[None, str, Sequence[str]] = None):
        """The trajectory as a pandas DataFrame (needs pandas), one row per sample.

        ``columns`` picks the columns: ``None`` (the default) the state ``t, x1, v1, x2, v2,
        mode, event`` (what earlier versions gave; every column where the robot lacks one of
        them); ``"all"`` every column of ``trajectory.csv``, in its order (``t, x1, v1, x2,
        v2, u, mode, event, drive_force, spring_force, body_friction, ground_friction`` for the
        two-mass robots); or a sequence of names of :attr:`columns`, in the order given.
        ``event`` is bool (the CSV writes 1 and 0)."""
        pd = _pandas("Run.to_pandas() needs pandas")
        if columns is None:
            names = _STATE_COLUMNS if set(_STATE_COLUMNS) <= set(self.columns) else self.columns
        elif isinstance(columns, str):
            if columns != "all":
                raise _error("columns", f"option `columns` = {columns!r} is not allowed: expected None, \"all\" or a list of names of {', '.join(self.columns)}")
            names = self.columns
        else:
            names = tuple(columns)
            for name in names:
                if name not in self.columns:
                    raise _error("columns", f"option `columns`: `{name}` is no column of the robot `{self.model}`'s trajectory; its columns: {', '.join(self.columns)}")
        return pd.DataFrame({name: getattr(self, name) for name in names}, columns=list(names))

    def __repr__(self) -> str:
        robot = "" if self.model == _DEFAULT_MODEL else f"model={self.model!r}, "
        return (
            f"Run({robot}t_end={self.t_end} s, mean_speed={self.mean_speed} m/s, "
            f"steady_speed={self.steady_speed} m/s, impacts={self.impacts}, "
            f"samples={len(self.t)})"
        )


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
) -> Run:
    """Simulate one run, as ``vibrobot simulate`` (with ``schedule``, as ``--schedule``).

    ``model`` names the robot (as ``--model``; one of :func:`models`); without it the robot is
    that of ``params``, else ``paper``. ``params`` (default: the robot's defaults, for
    ``paper`` the paper's input data) overridden by keyword parameters (``omega=50, F=300,
    t_end=10``, any key of the robot's :class:`Params`). ``method`` is ``"event"``
    (closed-form segments, the reference), ``"adaptive"`` (DOP853 segments, tolerance
    ``rtol``, default 1e-10) or ``"timestep"`` (Moreau–Jean, step ``dt``, default 1e-5 s) —
    :data:`METHODS`; ``max_steps`` bounds the event-driven integrators; ``steady_periods`` is
    the steady-speed window in excitation periods (default: the last half of the run). With
    ``record=True`` the trajectory is sampled every ``spacing`` seconds (default: 200 samples
    per period, at least 2000 in all, as ``vibrobot simulate --out``; at most 10 million of
    them) and at every mode switch. The GIL is released during the run, and Ctrl-C stops it
    (``KeyboardInterrupt``).

    ``schedule`` changes the drive in time: a list of stages, each a dict with ``until`` (the
    stage's end, s) and any of ``F``, ``omega`` and ``ramp`` — the ``[[stage]]`` tables of
    ``--schedule``'s TOML file. A stage steps to its values and holds them, or with
    ``ramp=True`` goes linearly from the values before to its own; a key left out keeps its
    value, and the phase stays continuous. Each change is a mode switch of the trajectory.

    A ``model`` other than the robot of ``params`` raises :class:`ParameterError` on
    ``model``, as does a name that is no robot's.
    """
    robot = _robot_for(model, params)
    merged = _merge_params(robot, params, values, simulate)
    stages = None if schedule is None else _stages(schedule)
    fields, trajectory = _core.simulate_run(
        robot.name,
        merged,
        str(method),
        _option("rtol", rtol, float),
        _option("dt", dt, float),
        _option("max_steps", max_steps, int, 2**64 - 1),
        _option("steady_periods", steady_periods, int, 2**32 - 1),
        _flag("record", record),
        _option("spacing", spacing, float),
        stages,
    )
    return Run(fields, trajectory, Params(robot.name, **dict(merged)))


_STAGE_KEYS = ("until", "F", "omega", "ramp")


def _stages(schedule: Any) -> List[Tuple[float, Optional[float], Optional[float], bool]]:
    """A schedule's stages as ``(until, F, omega, ramp)``; anything else is a ParameterError on
    ``schedule`` that names the stage (from 1) and the key."""
    if isinstance(schedule, (str, bytes, Mapping)) or not isinstance(schedule, Iterable):
        raise _error("schedule", f"schedule must be a list of stages (dicts with {', '.join(_STAGE_KEYS)}), not {schedule!r}")
    out = []
    for n, stage in enumerate(schedule, 1):
        if not isinstance(stage, Mapping):
            raise _error("schedule", f"stage {n} must be a dict with {', '.join(_STAGE_KEYS)}, not {stage!r}")
        unknown = [k for k in stage if k not in _STAGE_KEYS]
        if unknown:
            raise _error("schedule", f"stage {n}: unknown key `{unknown[0]}`; known: {', '.join(_STAGE_KEYS)}")
        if "until" not in stage:
            raise _error("schedule", f"stage {n}: `until` (the time the stage ends, s) is missing")

        def value(key: str) -> Optional[float]:
            v = stage.get(key)
            if v is None:
                return None
            try:
                return _number(key, v, "stage key")
            except ParameterError as e:
                raise _error("schedule", f"stage {n}: {e}") from None

        try:
            ramp = _flag("ramp", stage.get("ramp", False))
        except ParameterError as e:
            raise _error("schedule", f"stage {n}: {e}") from None
        out.append((value("until"), value("F"), value("omega"), ramp))
    return out


GridSpec = Mapping[str, Union[Sequence[float], np.ndarray, float]]


def _axes(robot: _Robot, grid: GridSpec, fixed: Mapping[str, Any]) -> List[Tuple[str, List[float]]]:
    """``grid``'s axes as ``(key, values)``, each value a number (the core checks the keys
    and the values against ``robot``'s parameters)."""
    if not isinstance(grid, Mapping) or len(grid) == 0:
        raise _error("grid", "grid must be a non-empty dict {key: values}")
    axes = []
    for key, values in grid.items():
        if key in fixed:
            raise _error(key, f"`{key}` is both a grid key and a fixed parameter: a key is either swept or set")
        arr = np.atleast_1d(np.asarray(values))
        if arr.ndim != 1:
            raise _error(key, f"grid key `{key}` needs a 1-D sequence of values")
        axes.append((key, [_number(key, v) for v in arr.tolist()]))
    return axes


def _frame(names: List[str], columns: List[bytes], statuses: List[str], n_grid: int):
    pd = _pandas("vibrobot.sweep returns a pandas DataFrame")
    data: Dict[str, Any] = {}
    for k, (name, col) in enumerate(zip(names, columns)):
        arr = np.frombuffer(col, dtype=np.float64)
        # Counts are integers, as in the CSV, unless a failed point left them empty.
        if k >= n_grid and name in _COUNTS and not np.isnan(arr).any():
            arr = arr.astype(np.int64)
        data[name] = arr
    data[names[-1]] = np.asarray(statuses, dtype=object)
    return pd.DataFrame(data, columns=names)


def _sweep_columns(
    model: str,
    axes: List[Tuple[str, List[float]]],
    base: List[Tuple[str, float]],
    steady_periods: Optional[int],
    threads: Optional[int],
    indices: Optional[Sequence[int]],
    force: bool = False,
):
    return _core.sweep_points(
        model,
        axes,
        base,
        _option("steady_periods", steady_periods, int, 2**32 - 1),
        _option("threads", threads, int),
        None if indices is None else [int(i) for i in indices],
        _flag("force", force),
    )


def sweep(
    grid: GridSpec,
    params: Optional[Params] = None,
    *,
    steady_periods: Optional[int] = None,
    threads: Optional[int] = None,
    force: bool = False,
    model: Optional[str] = None,
    **fixed: float,
):
    """Simulate every point of a grid, in parallel, as ``vibrobot sweep``.

    ``grid`` maps parameter keys to their values (``{"omega": np.linspace(10, 60, 51), "F":
    [100, 200]}``); several keys make a full factorial, the first key varying slowest.
    ``params`` and the keyword parameters ``fixed`` apply to every point (a key is either swept
    or fixed). ``model`` names the robot (as ``--model``; default: that of ``params``, else
    ``paper``; a conflict with ``params`` raises :class:`ParameterError` on ``model``), whose
    parameters the grid and ``fixed`` take. Points run on ``threads`` worker threads (default one per core) with the GIL
    released; a point that cannot finish does not stop the sweep: its ``status`` holds the
    error and its measurements are NaN. A grid of more than 10 million points is refused
    unless ``force=True`` (as ``vibrobot sweep --force``). Ctrl-C stops the sweep within about
    a run and raises ``KeyboardInterrupt``.

    Returns a pandas DataFrame with the columns of ``vibrobot sweep``'s CSV, in the same order
    and with the same values: the grid keys (``grid_t_end`` for a swept ``t_end``), every
    measurement of :func:`simulate` (counts as int64 unless a point failed), and ``status``
    (``"ok"`` or the error). For a grid of ``np.linspace`` axes it equals
    ``pandas.read_csv(..., float_precision="round_trip")`` of the CLI's file for the same grid
    (``--grid KEY=START:STOP:COUNT``), up to the dtype of columns whose values are all whole.
    """
    robot = _robot_for(model, params)
    axes = _axes(robot, grid, fixed)
    base = _merge_params(robot, params, fixed, sweep)
    names, columns, statuses = _sweep_columns(robot.name, axes, base, steady_periods, threads, None, force)
    return _frame(names, columns, statuses, len(axes))


def grid_size(grid: GridSpec, *, model: Optional[str] = None) -> int:
    """Number of points of ``grid`` (the product of its axes' lengths); a grid that
    :func:`sweep` refuses for the robot ``model`` (default ``paper``) raises the same
    ParameterError."""
    robot = _robot(model)
    return _core.grid_size(robot.name, _axes(robot, grid, {}))


def _points(axes: List[Tuple[str, List[float]]]) -> int:
    """Number of points of the checked ``axes``."""
    return math.prod(len(values) for _, values in axes)


def _sweep_chunk(
    model: str,
    axes: List[Tuple[str, List[float]]],
    base: List[Tuple[str, float]],
    steady_periods: Optional[int],
    threads: Optional[int],
    indices: Iterable[int],
    force: bool = False,
):
    """The rows ``indices`` of a sweep of the robot ``model``, as a DataFrame (one task of
    :mod:`vibrobot.dask`)."""
    names, columns, statuses = _sweep_columns(model, axes, base, steady_periods, threads, list(indices), force)
    return _frame(names, columns, statuses, len(axes))


class Optimum:
    """The outcome of :func:`optimize`: the best point found and how the search got there.

    Attributes, as the fields of ``vibrobot optimize --json``: ``best`` (``{key: value}`` of the
    varied parameters), ``objective`` (its value there), ``objective_name``, ``sense``
    (``"maximize"`` or ``"minimize"``), ``feasible`` (every constraint holds), ``violation``
    (the total relative violation, 0 when feasible), ``measurements`` (every measurement of
    :func:`simulate` at the best point, with ``method``, ``steps`` and ``rejected_steps``;
    ``None`` where that run fails), ``constraints`` (one ``{"constraint", "value",
    "satisfied"}`` per constraint, at the best point), ``simulations``,
    ``failed_simulations``, ``local_runs`` (Nelder–Mead runs) and ``seed``. ``params`` holds
    every parameter at the best point; ``history`` every simulation in order, as a pandas
    DataFrame with the columns of ``history.csv`` (``vibrobot optimize --out DIR``).
    """

    def __init__(self, fields: Dict[str, Any], params: Params):
        stages, columns = fields.pop("history")
        self._fields = fields
        self._stages = stages
        self._columns = [np.frombuffer(c, dtype=np.float64) for c in columns]
        self.params = params
        self.constraints = [dict(c) for c in fields["constraints"]]
        for k, v in fields.items():
            if k != "constraints":
                setattr(self, k, v)

    def summary(self) -> Dict[str, Any]:
        """The object ``vibrobot optimize --json`` prints, field for field (non-finite numbers
        as ``None``, as JSON has no such numbers)."""

        number = _number_or_none
        out: Dict[str, Any] = {}
        for k, v in self._fields.items():
            if k == "constraints":
                v = [dict(c, value=number(c["value"])) for c in self.constraints]
            elif isinstance(v, dict):
                v = {kk: number(vv) for kk, vv in v.items()}
            out[k] = number(v)
        return out

    @property
    def history(self):
        """Every simulation of the search, in order (needs pandas): ``simulation`` (from 1),
        ``stage`` (``initial`` or ``local<k>``), the varied parameters, the objective, the
        ``violation``, ``feasible`` (0 or 1) and ``best_<objective>``, the best feasible value
        so far (NaN before the first feasible point)."""
        pd = _pandas("Optimum.history needs pandas")
        *xs, objective, violation, best = self._columns
        name = self.objective_name
        data: Dict[str, Any] = {
            "simulation": np.arange(1, len(self._stages) + 1, dtype=np.int64),
            "stage": np.asarray(self._stages, dtype=object),
        }
        data.update(zip(self.best, xs))
        data[name] = objective
        data["violation"] = violation
        data["feasible"] = (violation == 0.0).astype(np.int64)
        data[f"best_{name}"] = best
        return pd.DataFrame(data)

    def __repr__(self) -> str:
        point = ", ".join(f"{k}={v!r}" for k, v in self.best.items())
        state = "feasible" if self.feasible else f"infeasible, violation {self.violation}"
        return (
            f"Optimum({point}: {self.objective_name} = {self.objective} ({self.sense}d), "
            f"{state}, {self.simulations} simulations)"
        )


def _ranges(vary: Mapping[str, Any], fixed: Mapping[str, Any], empty: bool = False) -> List[str]:
    """``{key: (lo, hi)}`` as the core's ``KEY=LO:HI`` ranges (shortest round-trip numbers);
    an empty dict only where ``empty``."""
    if not isinstance(vary, Mapping) or (len(vary) == 0 and not empty):
        raise _error("vary", "vary must be a non-empty dict {key: (lo, hi)}")
    specs = []
    for key, bounds in vary.items():
        if not isinstance(key, str):
            raise _error("vary", f"vary's keys must be parameter keys, not {key!r}")
        key = key.strip()
        if key in fixed:
            raise _error(key, f"`{key}` is both varied and a fixed parameter: a key is either varied or set")
        try:
            lo, hi = bounds
        except (TypeError, ValueError):
            raise _error("vary", f"vary[{key!r}] = {bounds!r} must be a pair (lo, hi)") from None
        lo, hi = _number(key, lo), _number(key, hi)
        specs.append(f"{key}={lo!r}:{hi!r}")
    return specs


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
) -> Optimum:
    """Search a box of parameters for the best run under constraints, as ``vibrobot optimize``.

    ``vary`` maps each varied parameter to its range (``{"F": (50, 300), "omega": (10, 60)}``);
    ``params`` and the keyword parameters ``fixed`` set the others (a key is either varied or
    fixed). ``model`` names the robot (as ``--model``; default: that of ``params``, else
    ``paper``), whose parameters ``vary``, ``fixed`` and the objective take. ``objective`` is any measurement of :func:`simulate`, ``efficiency``,
    ``cost_of_transport``, ``mean_power`` or a parameter; ``sense`` is ``"maximize"`` (the
    default, except for ``cost_of_transport``) or ``"minimize"``. ``constraints`` are
    ``"KEY<=VALUE"`` or ``"KEY>=VALUE"`` over the same names (``"max_rel_disp<=0.05"``,
    ``"F<=150"``). The search — a Latin hypercube of half the ``budget``, then Nelder–Mead runs
    from its best points, feasibility first — uses at most ``budget`` simulations, is the same
    for the same ``seed``, and runs its batches on ``threads`` worker threads (default one per
    core) with the GIL released; Ctrl-C stops it (``KeyboardInterrupt``). The budget is at most
    100,000 simulations.

    Returns an :class:`Optimum`, also where no point satisfies the constraints (then
    ``feasible`` is false and ``best`` is the least-violating point); bad input raises
    :class:`ParameterError` naming the argument, and a box where every simulation fails raises
    :class:`SimulationError`.
    """
    robot = _robot_for(model, params)
    specs = _ranges(vary, fixed)
    base = _merge_params(robot, params, fixed, optimize)
    if isinstance(constraints, str):
        constraints = [constraints]
    try:
        constraints = list(constraints)
    except TypeError:
        constraints = [constraints]
    if not all(isinstance(c, str) for c in constraints):
        raise _error("constraints", f"constraints must be strings KEY<=VALUE or KEY>=VALUE, not {constraints!r}")
    if sense is not None and not isinstance(sense, str):
        raise _error("sense", f"option `sense` = {sense!r} is not allowed: expected \"maximize\" or \"minimize\"")
    if not isinstance(objective, str):
        raise _error("objective", f"option `objective` = {objective!r} is not allowed: expected a name")
    fields = _core.optimize_run(
        robot.name,
        base,
        specs,
        objective,
        sense,
        constraints,
        _count("budget", budget),
        _count("seed", seed, 2**64 - 1),
        _option("steady_periods", steady_periods, int, 2**32 - 1),
        _option("threads", threads, int),
    )
    best = Params(robot.name, **dict(base)).replace(**fields["best"])
    return Optimum(fields, best)


class Drive:
    """The outcome of :func:`control`: the drive ``(F, omega)`` chosen for the target speed.

    Attributes, as the fields of ``vibrobot control --json``: ``F`` (N), ``omega`` (rad/s),
    ``target_speed``, ``predicted_speed`` (the map's, interpolated), ``achieved_speed`` (the
    steady speed of the verifying run), ``relative_error`` (of the achieved speed; NaN for a
    zero target), ``mean_power`` (W), ``prefer``, ``verifying_simulations`` and ``map`` (its
    axes ``F`` and ``omega`` as ``(lo, hi, points)``, the ``reachable`` speeds and its
    ``simulations``; not cached: ``cached`` false, ``cache_file`` None). ``params`` holds every
    parameter with the chosen drive; ``speed_map`` the map as a pandas DataFrame.
    """

    def __init__(self, fields: Dict[str, Any], params: Params):
        columns = fields.pop("speed_map")
        # The map's axes `(lo, hi, points)` and reachable range `(min, max)` as tuples.
        fields["map"] = {
            k: tuple(v) if isinstance(v, list) else v for k, v in fields["map"].items()
        }
        self._fields = fields
        self._columns = [np.frombuffer(c, dtype=np.float64) for c in columns]
        self.params = params
        for k, v in fields.items():
            setattr(self, k, v)

    def summary(self) -> Dict[str, Any]:
        """The object ``vibrobot control --json`` prints (non-finite numbers as ``None``;
        tuples as lists)."""
        out = {k: _number_or_none(v) for k, v in self._fields.items()}
        out["map"] = {
            k: list(v) if isinstance(v, tuple) else v for k, v in self._fields["map"].items()
        }
        return out

    @property
    def speed_map(self):
        """The speed map (needs pandas): one row per grid point, ``F`` varying fastest, with
        columns ``F, omega, steady_speed, mean_power`` (NaN where a run failed) — the columns
        of the CLI's cached map."""
        pd = _pandas("Drive.speed_map needs pandas")
        names = ("F", "omega", "steady_speed", "mean_power")
        return pd.DataFrame(dict(zip(names, self._columns)))

    def __repr__(self) -> str:
        return (
            f"Drive(F={self.F!r} N, omega={self.omega!r} rad/s: {self.achieved_speed} m/s "
            f"for the target {self.target_speed} m/s)"
        )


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
) -> Drive:
    """The drive ``(F, omega)`` that moves the robot at ``target_speed`` (steady speed, m/s), as
    ``vibrobot control``.

    A speed map of ``points`` per axis over the drive's ranges ``vary`` (``{"F": (lo, hi),
    "omega": (lo, hi)}``; default F = 0..300 N, omega = 10..60 rad/s) is computed on
    ``threads`` worker threads (default one per core) with the GIL released (Ctrl-C stops it:
    ``KeyboardInterrupt``); the target's
    contour is interpolated on it, the crossing that ``prefer`` picks (``"min-force"`` or
    ``"min-power"``) is verified by simulating it and refined where the run misses by more than
    ``tolerance`` (relative). ``params`` and ``fixed`` set the other parameters; the drive's
    ``F`` and ``omega`` are chosen, not fixed. ``model`` names the robot (as ``--model``;
    default: that of ``params``, else ``paper``). The map is computed on every call (the CLI
    caches it on disk): keep the :class:`Drive`, whose ``speed_map`` holds it.

    Bad input, and a target outside the speeds the map reaches, raise :class:`ParameterError`
    naming the argument; a target that no verified run reaches raises
    :class:`SimulationError`.
    """
    for key in ("F", "omega"):
        if key in fixed:
            raise _error(key, f"`{key}` is varied by control, which chooses F and omega: give its range in vary")
    robot = _robot_for(model, params)
    specs = [] if vary is None else _ranges(vary, fixed, empty=True)
    base = _merge_params(robot, params, fixed, control)
    if not isinstance(prefer, str):
        raise _error("prefer", f"option `prefer` = {prefer!r} is not allowed: expected \"min-force\" or \"min-power\"")
    fields = _core.control_run(
        robot.name,
        base,
        specs,
        _count("points", points),
        _number("target_speed", target_speed, "option"),
        prefer,
        _number("tolerance", tolerance, "option"),
        _option("steady_periods", steady_periods, int, 2**32 - 1),
        _option("threads", threads, int),
    )
    chosen = Params(robot.name, **dict(base)).replace(F=fields["F"], omega=fields["omega"])
    return Drive(fields, chosen)


# The steady-state analysis: periodic orbits of the stroboscopic map (the state sampled once
# per drive period, at the drive's phase), their Floquet multipliers, orbit diagrams,
# continuation and basins of attraction (the core's `steady` module).

#: The most drive periods a count of periods of the steady-state analysis can hold.
_MAX_PERIODS = 2**32 - 1


def _periods(name: str, value: Any) -> int:
    """A count of drive periods (``max_period``, ``transient_periods``, ...), or a
    ParameterError naming the option (the core checks its range)."""
    return _count(name, value, _MAX_PERIODS)


def _steady_base(
    model: Optional[str], params: Optional[Params], fixed: Mapping[str, Any], call: Any
) -> Tuple[_Robot, List[Tuple[str, float]]]:
    """The robot of a call of the steady-state analysis and its parameters (``params``
    overridden by ``fixed``), checked as :func:`simulate` checks them."""
    robot = _robot_for(model, params)
    return robot, _merge_params(robot, params, fixed, call)


def _key(key: Any, fixed: Mapping[str, Any]) -> str:
    """The varied parameter's key: a string, and not one of the ``fixed`` parameters."""
    if not isinstance(key, str):
        raise _error("key", f"option `key` = {_shown(key)} is not allowed: expected a parameter's key")
    if key in fixed:
        raise _error(key, f"`{key}` is both varied and a fixed parameter: a key is either varied or set")
    return key


def _table(columns: List[Tuple[str, str, Any]], call: str):
    """A table of the core, ``(name, dtype, cells)`` per column, as a pandas DataFrame: real
    numbers as float64, counts as int64, flags as bool, text as str (object) — the columns of
    the CLI's CSV files, in their order."""
    pd = _pandas(f"vibrobot.{call} returns pandas DataFrames")
    data = {
        name: np.asarray(cells, dtype=object) if dtype == "object" else np.frombuffer(cells, dtype=dtype)
        for name, dtype, cells in columns
    }
    return pd.DataFrame(data, columns=[name for name, _, _ in columns])


def orbit(
    params: Optional[Params] = None,
    *,
    model: Optional[str] = None,
    max_period: int = 8,
    transient_periods: int = 200,
    jacobian: str = "finite-differences",
    **fixed: float,
) -> Dict[str, Any]:
    """The periodic orbit the robot settles on, with its stability, as ``vibrobot orbit
    --json``.

    ``params`` and the keyword parameters ``fixed`` set the robot's parameters (``model``
    names the robot, as for :func:`simulate`); the run starts from their start state. After
    ``transient_periods`` drive periods the samples taken once per period show the orbit's
    period, the smallest ``k <= max_period`` over which they repeat, and Newton's method on
    the stroboscopic map converges on the orbit's fixed point. The state at the section is
    the start state with the platform's position taken out (positions relative to the
    platform's: ``x1_rel``, velocities as they are). ``jacobian`` is how the map's derivative,
    whose eigenvalues are the Floquet multipliers, is taken: ``"finite-differences"`` (of the
    map, the default) or ``"variational"`` (the variational equations with the events'
    saltation matrices). The GIL is released while it runs; Ctrl-C raises
    ``KeyboardInterrupt`` when the search ends.

    Returns a dict: ``period_multiple`` (``k``), ``multipliers`` (``[re, im]`` pairs,
    largest modulus first), ``stable`` (every multiplier inside the unit circle),
    ``stability`` (``"stable"``, ``"unstable"`` or ``"neutral"``: a multiplier within 1e-6 of
    the unit circle), ``spectral_radius``, ``steady_speed`` (m/s), ``advance_per_period`` (m),
    ``impacts_per_period``, ``events_per_period``, ``start`` (the start keys' values and
    ``xi`` that start a run on the orbit, the platform at 0: ``simulate(**start,
    t_end=k * period)`` comes back to it), ``fixed_point`` (the state at the section by
    component), ``period`` (the drive's, s), ``newton_iterations``, ``residual`` and
    ``jacobian``. Where no orbit is found (the samples do not repeat within ``max_period``
    periods, or Newton's method does not converge) it raises :class:`SimulationError` saying
    why; bad input raises :class:`ParameterError` naming the parameter or option.
    """
    robot, base = _steady_base(model, params, fixed, orbit)
    return _core.orbit_find(
        robot.name,
        base,
        _periods("max_period", max_period),
        _periods("transient_periods", transient_periods),
        str(jacobian),
    )


def bifurcate(
    key: str,
    values: Union[Sequence[float], np.ndarray],
    params: Optional[Params] = None,
    *,
    model: Optional[str] = None,
    transient_periods: int = 200,
    record_periods: int = 50,
    direction: str = "independent",
    threads: Optional[int] = None,
    **fixed: float,
):
    """The orbit diagram over the parameter ``key``, as ``vibrobot bifurcate``.

    For each of ``values`` (any sequence of numbers, ``np.linspace(20, 40, 201)``) the robot
    runs ``transient_periods`` drive periods, then ``record_periods`` periods sampled once
    per period at the drive's phase. ``direction`` orders and starts the runs:
    ``"independent"`` (the default: each value from the start state of ``params``, on
    ``threads`` worker threads, default one per core), ``"up"`` or ``"down"`` (the values in
    increasing or decreasing order, each run from the last state of the one before), or
    ``"both"`` (up, then down from where the upward sweep ended: every value twice — to see
    coexisting attractors). ``params``, ``fixed`` and ``model`` as for :func:`orbit`. The
    GIL is released, and Ctrl-C stops the diagram (``KeyboardInterrupt``).

    Returns a pandas DataFrame with one row per recorded period of each run, in the order of
    the runs: ``key``, ``direction``, ``sample`` (from 0), the state at the section by
    component (``x1_rel, v1, v2`` for the two-mass robots), the platform's ``advance`` over
    that period (m) and its ``speed`` (m/s), the run's ``mean_speed`` over its record and
    ``status`` (``"ok"``, or the error of a run that failed: one row of NaN) — the columns of
    ``vibrobot bifurcate --out``'s CSV. Bad input raises :class:`ParameterError` naming the
    argument.
    """
    robot, base = _steady_base(model, params, fixed, bifurcate)
    ((key, points),) = _axes(robot, {_key(key, fixed): values}, fixed)
    columns = _core.bifurcate_run(
        robot.name,
        base,
        key,
        points,
        _periods("transient_periods", transient_periods),
        _periods("record_periods", record_periods),
        str(direction),
        _option("threads", threads, int),
    )
    return _table(columns, "bifurcate")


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
    """The orbit at ``key = start`` followed to ``key = stop`` by pseudo-arclength
    continuation, with the bifurcations it passes, as ``vibrobot continue``.

    The orbit at ``start`` is found as :func:`orbit` finds it (``max_period``,
    ``transient_periods``), then followed, stable or not, until ``key`` leaves the range,
    the branch turns too sharply or runs off. ``params``, ``fixed`` and ``model`` as for
    :func:`orbit`. The GIL is released while it runs; Ctrl-C stops the branch after its next
    point and raises ``KeyboardInterrupt``.

    Returns a dict: ``points`` (a pandas DataFrame, one row per point of the branch in its
    order: ``point``, ``key``, the fixed point by component, ``steady_speed``,
    ``advance_per_period``, ``impacts_per_period``, ``events_per_period``, ``stable``
    (bool), ``spectral_radius`` and each multiplier as ``mu<i>_re``,
    ``mu<i>_im`` — ``continuation.csv`` of ``vibrobot continue --out DIR``),
    ``bifurcations`` (a DataFrame, possibly empty: ``kind`` — ``fold``,
    ``period-doubling``, ``neimark-sacker``, ``grazing`` or ``stick`` —, ``key``'s value
    there, the points it lies between, ``after`` and ``before``, and the multiplier that
    crossed, ``mu_re``, ``mu_im``, NaN for grazing and stick changes — ``bifurcations.csv``),
    ``period_multiple`` (the orbit's period in drive periods), ``ended`` (why the branch
    ends) and ``start`` (the orbit at ``start``, as :func:`orbit` reports it). Errors as for
    :func:`orbit`.
    """
    robot, base = _steady_base(model, params, fixed, continue_orbit)
    fields = _core.continue_run(
        robot.name,
        base,
        _key(key, fixed),
        _number("start", start, "option"),
        _number("stop", stop, "option"),
        _periods("max_period", max_period),
        _periods("transient_periods", transient_periods),
    )
    for name in ("points", "bifurcations"):
        fields[name] = _table(fields[name], "continue_orbit")
    return fields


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
    """The basins of attraction over a grid of two keys, as ``vibrobot basins``.

    ``grid`` maps exactly two keys to their values (``{"x1_0": np.linspace(-0.03, 0.03, 41),
    "v1_0": np.linspace(-1, 1, 41)}``: start keys, or any parameters), the first varying
    slowest, as in :func:`sweep`. From each cell the robot runs ``transient_periods`` drive
    periods, then ``4 * max_period`` periods whose samples show the period it settled on (up
    to ``max_period``) and its speed; cells of the same period and speed are one attractor
    (the direction of motion included). Cells run on ``threads`` worker threads (default one
    per core) with the GIL released; Ctrl-C stops the map (``KeyboardInterrupt``); a cell
    that cannot finish does not stop it. ``params``, ``fixed`` and ``model`` as for
    :func:`orbit`.

    Returns a dict of two pandas DataFrames: ``cells``, one row per cell — the two keys, its
    ``attractor`` (the index into ``attractors``, as text; empty for a failed cell), its
    ``period`` (0: none up to ``max_period``), its ``speed`` (m/s), the state at its last
    sample by component, and ``status`` — the columns of ``vibrobot basins --out``'s CSV;
    and ``attractors``, the most common first: ``attractor``, ``period``, ``speed`` (the mean
    of its cells'), ``cells`` and a ``label``. Bad input raises :class:`ParameterError`
    naming the argument (a grid of other than two keys: ``grid``).
    """
    robot, base = _steady_base(model, params, fixed, basins)
    axes = _axes(robot, grid, fixed)
    if len(axes) != 2:
        raise _error("grid", f"a basin map needs a grid of exactly two keys, not {len(axes)} ({', '.join(k for k, _ in axes)})")
    fields = _core.basins_run(
        robot.name,
        base,
        axes,
        _periods("transient_periods", transient_periods),
        _periods("max_period", max_period),
        _option("threads", threads, int),
    )
    return {name: _table(columns, "basins") for name, columns in fields.items()}
