"""pmabc: the PMABC quadcopter controller and its simulator (Rust), from Python.

The projection-modification robust adaptive backstepping controller (PMABC) of the paper
and the simulator of its study run in Rust; this package gives them to Python:

* :func:`simulate` runs a scenario (a built-in name such as ``"S1"``, a TOML file, TOML text
  or a dict) exactly as ``pmabc run`` does and returns the time series as numpy arrays named
  as the CSV columns, plus the summary.
* :func:`scenario` returns a scenario as a dict (edit it and pass it to :func:`simulate`).
* :class:`Controller` steps the core's discrete PMABC controller from Python.
* :class:`Plant` evaluates the paper's equations of motion, to check them against your own.
* :func:`sweep` runs a Monte Carlo sweep; :mod:`pmabc.ray` runs one on a Ray cluster.
* :func:`margin` finds how far one scenario field can be pushed before each controller fails.
* :mod:`pmabc.rotorpy` flies PMABC inside RotorPy.

Example::

    import pmabc
    out = pmabc.simulate("S1", duration=3.0)
    print(out["summary"]["status"]["kind"], out["z"][-1])
"""

from __future__ import annotations

import json
import os
import warnings
from typing import Any, Dict, List, Mapping, Optional, Sequence, Tuple, Union

import numpy as np

from . import _pmabc as _native
from ._pmabc import ScenarioError

__all__ = [
    "COLUMNS",
    "Controller",
    "Plant",
    "PRESETS",
    "ScenarioError",
    "SweepResult",
    "MarginResult",
    "builtin_names",
    "margin",
    "scenario",
    "simulate",
    "sweep",
]

#: The time-series columns, in the order of ``timeseries.csv``.
COLUMNS: Tuple[str, ...] = tuple(_native.columns())

#: Controller presets (spec §8). Only the non-oracle ones (``practical``, ``abc``) can be
#: used by :class:`Controller`, which, like flight code, has no access to the plant's truth.
PRESETS: Tuple[str, ...] = ("literal", "faithful", "corrected", "practical", "abc")

ScenarioLike = Union[str, "os.PathLike[str]", Mapping[str, Any]]
"""A built-in name (``"S1"``), a path to a TOML file, TOML text, or a dict."""


def builtin_names() -> List[str]:
    """The names of the built-in scenarios (``["S0", "S1", ...]``)."""
    return list(_native.builtin_names())


def _jsonable(v: Any) -> Any:
    """``json.dumps`` fallback for numpy scalars and arrays."""
    if isinstance(v, np.ndarray):
        return v.tolist()
    if isinstance(v, np.generic):
        return v.item()
    raise TypeError(f"{type(v).__name__} is not JSON serialisable")


def _dumps(v: Any) -> str:
    return json.dumps(v, default=_jsonable, allow_nan=True)


def _source(s: ScenarioLike) -> Tuple[str, str]:
    """Scenario text and its origin (for error messages) from any accepted form.

    Resolution order for a string follows the CLI: an existing file wins, then a built-in
    name, then TOML text.
    """
    if isinstance(s, Mapping):
        return _native.json_to_toml(_dumps(dict(s))), "<dict>"
    if isinstance(s, os.PathLike):
        path = os.fspath(s)
        with open(path, encoding="utf-8") as f:
            return f.read(), str(path)
    if not isinstance(s, str):
        raise TypeError(
            f"scenario must be a name, a path, TOML text or a dict, not {type(s).__name__}"
        )
    if os.path.isfile(s):
        with open(s, encoding="utf-8") as f:
            return f.read(), s
    src = _native.builtin_source(s)
    if src is not None:
        return src, f"built-in {s.upper()}"
    if "\n" in s or "=" in s:
        return s, "<string>"
    raise ScenarioError(
        f"`{s}` is neither a scenario file, a built-in scenario "
        f"({', '.join(builtin_names())}) nor TOML text"
    )


def scenario(name: ScenarioLike = "S1", *, explicit: bool = False) -> Dict[str, Any]:
    """A scenario as a dict, ready to edit and pass to :func:`simulate`.

    Args:
        name: a built-in name (case-insensitive), a path, TOML text or a dict.
        explicit: write out every value the file inherits from ``vehicle.set`` and
            ``controller.preset`` (every vehicle field, switch and gain), as
            ``pmabc scenario print --explicit`` does. By default the dict holds only what the
            file states.

    Raises:
        ScenarioError: the scenario does not parse or does not validate (only checked when
            ``explicit`` is set; :func:`simulate` always checks).
    """
    text, origin = _source(name)
    if explicit:
        text = _native.print_scenario(text, origin, True)
    out: Dict[str, Any] = json.loads(_native.toml_to_json(text))
    return out


def simulate(
    scenario: ScenarioLike,
    *,
    preset: Optional[str] = None,
    dt: Optional[float] = None,
    duration: Optional[float] = None,
    log_every: Optional[int] = None,
    controller: Optional[str] = None,
) -> Dict[str, Any]:
    """Run a scenario as ``pmabc run`` does, and return its time series and summary.

    The GIL is released while the simulation runs, so several simulations can run in
    threads at once.

    Args:
        scenario: a built-in name (``"S1"``), a path to a TOML file, TOML text, or a dict (for
            example from :func:`scenario`).
        preset: replaces ``controller.preset`` (as ``--preset``).
        dt: replaces the step ``dt`` [s] (as ``--dt``).
        duration: replaces ``duration`` [s] (as ``--duration``).
        log_every: replaces ``log_every`` (as ``--log-every``).
        controller: ``"pmabc"``, ``"pid"`` or ``"se3"`` replaces ``controller.kind`` (as
            ``--controller``; ``preset`` then only goes with ``"pmabc"``).

    Returns:
        A dict with one 1-D float64 array per CSV column (:data:`COLUMNS`: ``"t"``, ``"x"``,
        …, ``"flags"``), holding exactly the values ``timeseries.csv`` would, and
        ``"summary"``, the content of ``summary.json`` as a dict (status, metrics, …). A
        flight that stopped was flown again at a quarter of its step, and
        ``summary["status"]["step_check"]["verdict"]`` says whether the step size
        (``"step_size"``) or the closed loop (``"converged"``) stopped it (``None`` for a
        completed flight; docs/scenarios.md, "Was it the step?").

    Raises:
        ScenarioError: the scenario was rejected (the message names the key path).

    Example:
        >>> out = simulate("S0", duration=0.5)
        >>> out["summary"]["status"]["ok"]
        True
    """
    text, origin = _source(scenario)
    data, summary, notes = _native.simulate(
        text, origin, preset, dt, duration, log_every, controller
    )
    for n in notes:
        warnings.warn(n, stacklevel=2)
    out: Dict[str, Any] = {name: data[i] for i, name in enumerate(COLUMNS)}
    out["summary"] = json.loads(summary)
    return out


def _merge(base: Dict[str, Any], over: Mapping[str, Any], path: str = "") -> None:
    """Deep-merge ``over`` into ``base``. A dict with a ``"kind"`` key (a tagged switch such
    as ``{"kind": "smooth", "eps": 0.2}``) replaces the value instead of merging into it.
    Unknown keys are kept, so the Rust schema rejects them with their name."""
    for k, v in over.items():
        cur = base.get(k)
        if isinstance(v, Mapping) and isinstance(cur, dict) and "kind" not in v:
            _merge(cur, v, f"{path}{k}.")
        else:
            base[k] = dict(v) if isinstance(v, Mapping) else v


def settings(preset: str = "practical", **overrides: Any) -> Dict[str, Any]:
    """The full controller settings of a preset (Table 2 gains, spec §8 switches, the
    controller's vehicle model) as a dict, with ``overrides`` deep-merged in.

    Example:
        >>> s = settings("practical", roll={"c1": 10.0}, model={"m_o": 0.5})
        >>> s["roll"]["c1"], s["model"]["m_o"], s["model"]["ix"]
        (10.0, 0.5, 0.0085136)
    """
    base: Dict[str, Any] = json.loads(_native.preset_settings(preset, None))
    _merge(base, json.loads(_dumps(overrides)))
    return base


RefValue = Union[float, Sequence[float]]
"""A reference: its value, or (value, first derivative, second derivative)."""

_REF_KEYS = ("z", "phi", "theta", "psi", "x", "y")


def _vector(name: str, v: Any, n: int) -> List[float]:
    """``v`` as n floats; anything but a one-dimensional sequence of n numbers is refused,
    naming the argument and the shape it had (a (3, 4) array holds 12 numbers, but not a
    state)."""
    a = np.asarray(v, dtype=float)
    if a.shape != (n,):
        raise ValueError(f"{name} must be a one-dimensional array of {n} numbers, got shape {a.shape}")
    return [float(x) for x in a]


def _ref3(key: str, v: RefValue) -> List[float]:
    if np.ndim(v) == 0:
        return [float(v), 0.0, 0.0]  # type: ignore[arg-type]
    vals = [float(a) for a in np.asarray(v, dtype=float).ravel()]
    if not 1 <= len(vals) <= 3:
        raise ValueError(f"reference {key!r} must be a value or (value, rate, acceleration)")
    return vals + [0.0] * (3 - len(vals))


class Controller:
    """The discrete PMABC controller of ``pmabc-core``, stepped from Python.

    It wraps the core's ``Discrete<Pmabc>`` built with ``Pmabc::for_flight``: settings that
    would read the simulator's truth (oracle signs or accelerations, i.e. the ``literal``,
    ``faithful`` and ``corrected`` presets) are refused, because a controller outside the
    simulator has no truth to read. Use ``practical`` (the default) or ``abc``.

    Each :meth:`update` first advances the controller's own states (adaptive estimates,
    filters) from the previous call's time to ``t`` with forward Euler in sub-steps of at
    most ``max_step`` seconds, holding the previous measurement, then evaluates the law at
    the new measurement.

    Args:
        preset: ``"practical"`` or ``"abc"``.
        max_step: largest Euler sub-step of the controller states [s]. The default, 0.1 ms,
            is the paper's simulation step; with Table 2's gains on the paper's vehicle,
            forward Euler on the controller states diverges at 1 ms.
        **settings: overrides of the preset's settings, deep-merged (see :func:`settings`):
            ``roll``, ``pitch``, ``yaw`` (``c1``, ``c2``, ``gamma``, …), ``altitude``,
            ``position``, ``switches``, ``model`` (the controller's vehicle model: ``m_o``,
            ``ix``, ``iy``, ``iz``, ``g``, ``k``, ``b``, ``l``, ``i_m``, ``omega_max``, …),
            ``prior_scale``, ``m_p_max``. Unknown keys are rejected.

    Example:
        >>> c = Controller("practical")
        >>> x = np.zeros(12); x[4] = 1.0          # hovering at z = 1 m
        >>> u = c.update(0.0, x, {"z": 1.0})
        >>> bool(abs(u[0] - 1.5 * 9.8) < 1e-9)    # U1 = m_o g at the equilibrium
        True
    """

    def __init__(self, preset: str = "practical", *, max_step: float = 1e-4, **settings_: Any):
        self._settings = settings(preset, **settings_)
        self._native = _native.Controller(_dumps(self._settings), float(max_step))

    @property
    def settings(self) -> Dict[str, Any]:
        """The settings in force (after validation), as a dict."""
        out: Dict[str, Any] = json.loads(self._native.settings())
        return out

    def reset(self) -> None:
        """Back to the initial state (estimates 0, filters at rest); the next
        :meth:`update` starts a new time base."""
        self._native.reset()

    def set_saturated(self, saturated: bool) -> None:
        """Tell the law whether the actuators currently saturate (spec §6.6)."""
        self._native.set_saturated(bool(saturated))

    def set_hold_adaptation(self, hold: bool) -> None:
        """Hold (or release) every adaptive estimate, e.g. from the trigger pull until the
        recoil has settled (docs/errata.md N6); the command is unaffected."""
        self._native.set_hold_adaptation(bool(hold))

    def update(
        self,
        t: float,
        state: Union[Sequence[float], np.ndarray],
        reference: Mapping[str, RefValue],
    ) -> np.ndarray:
        """Advance to time ``t`` [s] and return the commands ``[U1, U2, U3, U4]``.

        Args:
            t: time [s], non-decreasing between calls (until :meth:`reset`).
            state: the 12 plant states ``[x, ẋ, y, ẏ, z, ż, φ, φ̇, θ, θ̇, ψ, ψ̇]`` (m, m/s,
                rad, rad/s; z up, ZYX Euler angles and their rates).
            reference: ``z``, ``phi``, ``theta``, ``psi`` and optionally ``x`` with ``y``,
                each a value or ``(value, rate, acceleration)``; missing ones are 0. With
                ``x`` and ``y`` the position loop (44) computes the roll and pitch
                references and ``phi``/``theta`` are ignored.

        Returns:
            ``[U1 (N), U2, U3, U4 (N·m)]``: collective thrust and body torques.
        """
        unknown = set(reference) - set(_REF_KEYS)
        if unknown:
            raise ValueError(
                f"unknown reference keys {sorted(unknown)} (allowed: {', '.join(_REF_KEYS)})"
            )
        has_x, has_y = "x" in reference, "y" in reference
        if has_x != has_y:
            raise ValueError("the position references x and y go together")
        flat: List[float] = []
        for k in _REF_KEYS:
            flat += _ref3(k, reference.get(k, 0.0))
        x = _vector("state", state, 12)
        u = self._native.update(float(t), x, flat, has_x)
        return np.array(u, dtype=float)

    def estimates(self) -> Dict[str, Any]:
        """The adaptive estimates after the last update: ``beta_phi``, ``beta_theta``
        (kg·m²), ``beta_psi``, ``rho`` (rad/s²), ``chi``, ``d`` (N·m), ``beta_z2``, ``m_p``,
        ``mass`` (kg, m̂ = m_o + m̂_p), ``f`` (projection functions, ≤ 0 inside the set) and
        ``f_mass``. Vectors are numpy arrays."""
        e: Dict[str, Any] = json.loads(self._native.estimates())
        return {k: np.array(v, dtype=float) if isinstance(v, list) else v for k, v in e.items()}

    def status(self) -> Dict[str, List[str]]:
        """Controller flags by name: ``"last"`` (the last update) and ``"sticky"`` (every
        update since the last reset), e.g. ``["projection_active", "reference_clipped"]``."""
        last, sticky = self._native.status()
        return {"last": list(last), "sticky": list(sticky)}

    def state(self) -> np.ndarray:
        """The controller state vector (32 entries; layout in ``pmabc_core::control::state``)."""
        return np.array(self._native.state(), dtype=float)


class Plant:
    """The paper's equations of motion, eq. (1)/(3) with erratum E1 corrected.

    State ``[x, ẋ, y, ẏ, z, ż, φ, φ̇, θ, θ̇, ψ, ψ̇]``, z-up world, ZYX Euler angles, thrust
    along body +z: ``ẍ = (U₁/m)(S_θC_φC_ψ + S_φS_ψ)``, ``ÿ = (U₁/m)(S_θC_φS_ψ − S_φC_ψ)``,
    ``z̈ = (U₁/m)C_θC_φ − g``, and the rotational rows written in Euler-angle rates.

    Args:
        params: vehicle parameters overriding Table 1 (``m_o``, ``ix``, ``iy``, ``iz``, ``g``,
            ``k``, ``b``, ``l``, ``i_m``, ``omega_min``, ``omega_max``, …); validated.
        m_p: payload mass [kg]; the plant's mass is ``m_o + m_p``.
        y_accel: ``"standard"`` (default, E1 corrected) or ``"paper"`` (the printed sign).

    Example:
        >>> p = Plant()
        >>> x = np.zeros(12)
        >>> float(p.derivative(0.0, x, [0, 0, 0, 0])[5])   # free fall
        -9.8
    """

    def __init__(
        self,
        params: Optional[Mapping[str, float]] = None,
        *,
        m_p: float = 0.0,
        y_accel: str = "standard",
    ):
        full = json.loads(_native.vehicle_params(_dumps(dict(params or {}))))
        self._native = _native.Plant(_dumps(full), float(m_p), y_accel)

    @property
    def params(self) -> Dict[str, float]:
        """The vehicle parameters in force (Table 1 plus the overrides)."""
        out: Dict[str, float] = json.loads(self._native.params())
        return out

    @property
    def mass(self) -> float:
        """Total mass m_o + m_p [kg]."""
        return float(self._native.mass())

    def omega_phi(self, u: Sequence[float]) -> float:
        """Ω_Φ [rad/s] for the commands ``u``, as :meth:`derivative` uses by default and as
        the simulator and the controllers evaluate it (spec §1.5 gap 4): the rotor speeds of
        the inverse mixer (2) at (U₁, U₄) with U₂ = U₃ = 0, saturated. U₂ and U₃ enter Ω_Φ only
        at second order and are not read.

        >>> import pmabc
        >>> p = pmabc.Plant()
        >>> p.omega_phi([15.0, 0.3, -0.2, 0.01]) == p.omega_phi([15.0, 0.0, 0.0, 0.01])
        True
        """
        return float(self._native.omega_phi([float(v) for v in u]))

    def derivative(
        self,
        t: float,
        x: Sequence[float],
        u: Sequence[float],
        disturbances: Optional[Mapping[str, Sequence[float]]] = None,
        *,
        omega_phi: Optional[float] = None,
    ) -> np.ndarray:
        """Ẋ = f(t, X, U, disturbances) for the 12 states (the model is time-invariant; ``t``
        is accepted for the usual ``f(t, x, u)`` signature).

        Args:
            t: time [s] (unused).
            x: the 12 states.
            u: ``[U1 (N), U2, U3, U4 (N·m)]`` as applied.
            disturbances: any of ``rho`` (3, ϱ_φ, ϱ_θ, ϱ_ψ of eq. (45) [rad/s²], added to the
                angular accelerations), ``recoil`` (2, d_φ, d_θ [rad/s²], subtracted),
                ``force`` (3, world frame [N], divided by the mass), ``torque`` (3, body axes
                [N·m], divided by the axis inertia).
            omega_phi: rotor gyroscopic speed Ω_Φ [rad/s]; default :meth:`omega_phi` of ``u``.
        """
        d = dict(disturbances or {})
        sizes = {"rho": 3, "recoil": 2, "force": 3, "torque": 3}
        unknown = set(d) - set(sizes)
        if unknown:
            raise ValueError(
                f"unknown disturbances {sorted(unknown)} (allowed: {', '.join(sizes)})"
            )
        ext: List[float] = []
        for k, n in sizes.items():
            v = np.asarray(d.get(k, np.zeros(n)), dtype=float).ravel()
            if v.shape != (n,):
                raise ValueError(f"disturbance {k!r} must have {n} entries")
            ext += [float(a) for a in v]
        xs = _vector("x", x, 12)
        us = _vector("u [U1, U2, U3, U4]", u, 4)
        out = self._native.derivative(xs, us, ext, omega_phi)
        return np.array(out, dtype=float)


from ._sweep import SweepResult, sweep  # noqa: E402  (needs the helpers above)
from ._margin import MarginResult, margin  # noqa: E402
