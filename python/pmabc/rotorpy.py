"""PMABC as a RotorPy controller.

:class:`PMABCController` follows RotorPy's controller interface (``__init__(quad_params)``,
``update(t, state, flat_output) -> dict``) for a vehicle built with
``control_abstraction='cmd_ctbm'``: it returns the collective thrust ``cmd_thrust`` [N] and
the body moments ``cmd_moment`` [N·m], plus the other keys RotorPy's plotter reads.

Conventions (checked against both codes):

* RotorPy's world frame is z-up and its body frame has the thrust along body +z, as the
  paper's plant does (``ẍ = (U₁/m)(S_θC_φC_ψ + S_φS_ψ)``, ``ÿ = (U₁/m)(S_θC_φS_ψ − S_φC_ψ)``,
  ``z̈ = (U₁/m)C_θC_φ − g``). Its quaternion ``q = [i, j, k, w]`` maps body to world,
  ``R = R_z(ψ)R_y(θ)R_x(φ)``, so the paper's ZYX angles are
  ``φ = atan2(R₂₁, R₂₂)``, ``θ = −asin(R₂₀)``, ``ψ = atan2(R₁₀, R₀₀)``
  (:func:`quat_to_euler`), and the Euler-angle rates follow from the body rates ``w`` by
  the ZYX kinematics (:func:`body_rates_to_euler_rates`). The measured ψ is unwrapped to
  within π of the reference yaw, so the yaw error never jumps by 2π.
* U₁ → ``cmd_thrust``; (U₂, U₃, U₄) → ``cmd_moment`` (torques about the body axes). With
  ``cmd_ctbm`` RotorPy's own mixer turns them into rotor speeds, so the difference between
  the paper's "+" rotor layout and RotorPy's "X" layout does not matter.
* The position loop (44) follows RotorPy's flat outputs: x_d, y_d with their first two
  derivatives from ``flat_output['x']``, ``['x_dot']``, ``['x_ddot']``; z_d likewise from the
  third components; ψ_d from ``flat_output['yaw']``, ``['yaw_dot']`` (and ``['yaw_ddot']``
  when present).

The nominal model (:func:`nominal_model`) comes from ``quad_params``: mass, the principal
inertias, g = 9.81 (RotorPy's value), k = ``k_eta``, b = ``k_m``, the arm length from
``rotor_pos`` and the rotor-speed limits. RotorPy models no rotor gyroscopic torque, so the
nominal rotor inertia I_m is 0, which is RotorPy's truth; with the scaled gains the β̂₃
estimates (the gyroscopic parameter) are not adapted (γ₃ = 0, see below) and stay at 0. Only non-oracle presets can fly (``practical``, ``abc``):
RotorPy's truth is not the controller's to read (``Pmabc::for_flight``).

Gains (``gains="scaled"``, the default): Table 2 is tuned for the paper's 1.5 kg,
0.0085 kg·m² vehicle with ideal actuators and a continuous-time controller; its inner rate
gain c₂/I ≈ 560 s⁻¹ cannot run at RotorPy's 100 Hz with its 5 ms motor lag. The scaled set
(:func:`scaled_gains`) keeps the paper's structure and rescales by the vehicle:

* attitude: c₂ (torque level, N·m·s/rad) = I_axis · ``rate_bandwidth`` (roll and pitch
  40 s⁻¹, yaw 20 s⁻¹); c₁ kept (20 s⁻¹); adaptation rates γ₁, γ₂ scaled by I_axis/I_paper so
  that an estimate moves by the same fraction of its true value per unit of signal; γ₃ = 0
  (β₃ is the rotor inertia I_m, which RotorPy does not have: adapted, its regressor Ω_Φθ̇
  correlates with unmodelled effects and β̂₃ drifts to the projection boundary, which
  destabilises the hover); the DI weights and the disturbance-estimator rates (already per
  unit of inertia) kept;
* altitude: c_z2 (force level) and the mass adaptation rate γ_z1 scaled by m/m_paper;
* position: c_x1 = c_y1 = 2 s⁻¹ and c_x2 = c_y2 = 1 (Table 2's 0.48 and 5 put one pole at
  −49 s⁻¹, faster than the slowed attitude loop can follow, and the other at −0.7 s⁻¹), and
  the tilt limit θ_max = 0.25 rad on each of u_x, u_y (at most 0.36 rad combined: more
  combined roll and pitch than that flipped the Hummingbird on diagonal steps);
* payload bound: the mass estimate is projected onto [0, m] (a payload up to the vehicle's
  own mass) instead of [0, 2] kg.

``gains="table2"`` keeps Table 2 as printed (for a vehicle and rate that can take it). Every
gain can still be overridden by keyword (``roll={"c2": ...}``), as in :class:`pmabc.Controller`.

Actuator limits: RotorPy clips each rotor's speed to [Ω_min, Ω_max] and a rotor cannot push
down, so a wrench outside that range comes out distorted (wrong torques at the wrong
thrust). The adapter therefore hands RotorPy the realisable wrench: thrust clipped to the
rotors' range, then the yaw moment given up first and the roll and pitch moments only if
they alone do not fit (spec §6.6, :meth:`PMABCController.limit`). Without this, the paper's transients (the command filter
asks for hundreds of rad/s² at the start) saturate the Hummingbird's rotors and the
adaptation, which assumes its commands were applied, diverges. The adapter also reports the
limiting to the controller (``set_saturated``), which shows it in ``status()``; the
adaptation is frozen on it only with ``switches={"freeze_on_saturation": True}``, off in the
presets (frozen, the diagonal-step cases above converged less often).

A mass change in flight: RotorPy's ``Multirotor`` caches its weight at construction, so
change the mass with :func:`set_vehicle_mass`, which updates both ``mass`` and ``weight``.
"""

from __future__ import annotations

import math
from typing import Any, Callable, Dict, List, Mapping, Optional, Sequence, Tuple

import numpy as np

from . import Controller, _merge

__all__ = [
    "PMABCController",
    "body_rates_to_euler_rates",
    "fly",
    "nominal_model",
    "quat_to_euler",
    "scaled_gains",
    "set_vehicle_mass",
]

#: The paper's vehicle, which Table 2 is tuned for: mass [kg] and roll inertia [kg·m²].
PAPER_MASS = 1.5
PAPER_INERTIA = 0.0085136
#: RotorPy's gravitational acceleration [m/s²].
ROTORPY_G = 9.81


def quat_to_euler(q: Sequence[float]) -> Tuple[float, float, float]:
    """ZYX Euler angles (φ, θ, ψ) [rad] of a unit quaternion ``[i, j, k, w]`` (body → world,
    scipy's order), with ``R = R_z(ψ) R_y(θ) R_x(φ)``."""
    x, y, z, w = (float(v) for v in q)
    n = math.sqrt(x * x + y * y + z * z + w * w)
    x, y, z, w = x / n, y / n, z / n, w / n
    r20 = 2.0 * (x * z - w * y)
    r21 = 2.0 * (y * z + w * x)
    r22 = 1.0 - 2.0 * (x * x + y * y)
    r10 = 2.0 * (x * y + w * z)
    r00 = 1.0 - 2.0 * (y * y + z * z)
    phi = math.atan2(r21, r22)
    theta = -math.asin(max(-1.0, min(1.0, r20)))
    psi = math.atan2(r10, r00)
    return phi, theta, psi


def body_rates_to_euler_rates(
    phi: float, theta: float, w: Sequence[float]
) -> Tuple[float, float, float]:
    """ZYX Euler-angle rates (φ̇, θ̇, ψ̇) [rad/s] from body rates ``w = (p, q, r)``:
    ``φ̇ = p + (q S_φ + r C_φ) T_θ``, ``θ̇ = q C_φ − r S_φ``, ``ψ̇ = (q S_φ + r C_φ)/C_θ``."""
    p, q, r = (float(v) for v in w)
    sf, cf = math.sin(phi), math.cos(phi)
    ct = math.cos(theta)
    a = q * sf + r * cf
    return p + a * math.tan(theta), q * cf - r * sf, a / ct


def _arm_length(quad_params: Mapping[str, Any]) -> float:
    pos = quad_params.get("rotor_pos")
    if not pos:
        return 0.17
    return float(np.mean([np.linalg.norm(np.asarray(r, dtype=float)) for r in pos.values()]))


def nominal_model(quad_params: Mapping[str, Any]) -> Dict[str, float]:
    """The controller's vehicle model (``VehicleParams`` fields) from RotorPy's
    ``quad_params``: m_o = ``mass``, I = ``Ixx``, ``Iyy``, ``Izz``, g = 9.81, k = ``k_eta``,
    b = ``k_m``, l = mean rotor distance from ``rotor_pos``, Ω limits =
    ``rotor_speed_min``/``max``, and I_m = 0 (RotorPy has no rotor gyroscopic torque)."""
    return {
        "m_o": float(quad_params["mass"]),
        "ix": float(quad_params["Ixx"]),
        "iy": float(quad_params["Iyy"]),
        "iz": float(quad_params["Izz"]),
        "g": ROTORPY_G,
        "k": float(quad_params["k_eta"]),
        "b": float(quad_params["k_m"]),
        "l": _arm_length(quad_params),
        "omega_min": float(quad_params.get("rotor_speed_min", 0.0)),
        "omega_max": float(quad_params["rotor_speed_max"]),
        "i_m": 0.0,
    }


def scaled_gains(
    quad_params: Mapping[str, Any],
    *,
    rate_bandwidth: Tuple[float, float, float] = (40.0, 40.0, 20.0),
    base: Optional[Mapping[str, Any]] = None,
) -> Dict[str, Any]:
    """Table 2 rescaled to a RotorPy vehicle (see the module docstring for the rules).

    Args:
        quad_params: RotorPy's vehicle parameters.
        rate_bandwidth: c₂/I for roll, pitch, yaw [1/s].
        base: the preset's settings (from :func:`pmabc.settings`) to scale; Table 2 with the
            practical preset when omitted.

    Returns:
        Settings overrides (``roll``, ``pitch``, ``yaw``, ``altitude``, ``position``,
        ``switches``, ``m_p_max``) to merge into a preset.
    """
    from . import settings as _settings

    s = dict(base) if base is not None else _settings("practical")
    m = float(quad_params["mass"])
    inertias = (float(quad_params["Ixx"]), float(quad_params["Iyy"]), float(quad_params["Izz"]))
    out: Dict[str, Any] = {}
    for ch, inertia, wb in zip(("roll", "pitch", "yaw"), inertias, rate_bandwidth):
        g = s[ch]
        scale = inertia / PAPER_INERTIA
        gamma = [v * scale for v in g["gamma"]]
        # β₃ is the rotor inertia I_m (roll, pitch): RotorPy has no rotor gyroscopic torque,
        # so its true value is 0 and it is not adapted. Adapted, its regressor Ω_Φθ̇ (Ω_Φ
        # follows U₄ through the paper's mixer) correlates with unmodelled effects and β̂₃
        # drifts to the projection boundary, which destabilises the hover.
        if ch != "yaw":
            gamma[2] = 0.0
        out[ch] = {"c2": inertia * wb, "gamma": gamma}
    sm = m / PAPER_MASS
    a = s["altitude"]
    out["altitude"] = {"c_z2": a["c_z2"] * sm, "gamma_z1": a["gamma_z1"] * sm}
    # tilt_max bounds u_x and u_y of (44) one by one (spec §2.9), so a diagonal error asks for
    # up to asin(√2·sin θ_max) of combined tilt: 0.74 rad at the default 0.5. On RotorPy's
    # rigid body (whose rotation the paper's Euler-rate model only approximates away from
    # hover) that much combined roll and pitch drove β̂_φ1, β̂_θ1 across their projection balls
    # within one 10 ms step and flipped the vehicle, even for a 0.1 m diagonal step (audit of
    # 15 December: 1 of 18 diagonal and tilted-start cases converged, against 18 of 18 with
    # θ_max = 0.25 rad, i.e. at most 0.36 rad combined; circle and payload unchanged).
    out["position"] = {"c_x1": 2.0, "c_y1": 2.0, "c_x2": 1.0, "c_y2": 1.0, "tilt_max": 0.25}
    out["switches"] = {"mass_bounds": {"kind": "interval", "lo": 0.0, "hi": m}}
    out["m_p_max"] = m
    return out


def set_vehicle_mass(vehicle: Any, mass: float) -> None:
    """Change a RotorPy ``Multirotor``'s mass in flight (a payload picked up or dropped).

    ``Multirotor`` computes ``v̇ = (weight + F)/mass`` with ``weight`` cached at
    construction, so both are updated; inertia is left as it is."""
    vehicle.mass = float(mass)
    vehicle.weight = np.array([0.0, 0.0, -vehicle.mass * vehicle.g])


class PMABCController:
    """PMABC (``pmabc-core``'s discrete controller) as a RotorPy controller, for
    ``Multirotor(quad_params, control_abstraction='cmd_ctbm')``.

    Args:
        quad_params: RotorPy's vehicle parameters (``rotorpy.vehicles.*_params``); the
            nominal model and, with ``gains="scaled"``, the gains come from it.
        preset: ``"practical"`` (default) or ``"abc"``; oracle presets are refused.
        gains: ``"scaled"`` (default, :func:`scaled_gains`) or ``"table2"`` (as printed).
        rate_bandwidth: c₂/I of roll, pitch, yaw [1/s] for the scaled gains.
        max_step: largest Euler sub-step of the controller's own states [s].
        **settings: further overrides of the controller settings, deep-merged last (for
            example ``position={"c_x2": 2.0}`` or ``model={"m_o": 0.55}``).

    Example::

        from rotorpy.vehicles.multirotor import Multirotor
        from rotorpy.vehicles.hummingbird_params import quad_params
        from rotorpy.trajectories.circular_traj import ThreeDCircularTraj
        from rotorpy.environments import Environment
        from pmabc.rotorpy import PMABCController
        env = Environment(Multirotor(quad_params, control_abstraction="cmd_ctbm"),
                          PMABCController(quad_params), ThreeDCircularTraj(), sim_rate=100)
        result = env.run(t_final=10)
    """

    def __init__(
        self,
        quad_params: Mapping[str, Any],
        preset: str = "practical",
        *,
        gains: str = "scaled",
        rate_bandwidth: Tuple[float, float, float] = (40.0, 40.0, 20.0),
        max_step: float = 1e-4,
        **settings: Any,
    ):
        from . import settings as _settings

        if gains not in ("scaled", "table2"):
            raise ValueError(f"gains = {gains!r} is not allowed (must be 'scaled' or 'table2')")
        over: Dict[str, Any] = {"model": nominal_model(quad_params)}
        if gains == "scaled":
            base = _settings(preset, **over)
            _merge(over, scaled_gains(quad_params, rate_bandwidth=rate_bandwidth, base=base))
        _merge(over, settings)
        self.quad_params = quad_params
        self.controller = Controller(preset, max_step=max_step, **over)
        self._psi_ref_prev = 0.0
        k_eta = float(quad_params["k_eta"])
        self._k_eta = k_eta
        self._w_min = float(quad_params.get("rotor_speed_min", 0.0))
        self._w_max = float(quad_params["rotor_speed_max"])
        self._tm_to_f = self._allocation(quad_params)

    @staticmethod
    def _allocation(quad_params: Mapping[str, Any]) -> Optional[np.ndarray]:
        """RotorPy's [T; M] → rotor-thrust matrix (as ``Multirotor`` builds it), or None
        when the geometry is not given."""
        pos = quad_params.get("rotor_pos")
        dirs = quad_params.get("rotor_directions")
        if not pos or dirs is None:
            return None
        k = float(quad_params["k_m"]) / float(quad_params["k_eta"])
        cols = [np.cross(np.asarray(pos[key], dtype=float), [0.0, 0.0, 1.0])[:2] for key in pos]
        f_to_tm = np.vstack(
            (np.ones((1, len(cols))), np.array(cols).T, (k * np.asarray(dirs, dtype=float))[None, :])
        )
        return np.linalg.inv(f_to_tm)

    def limit(self, thrust: float, moment: np.ndarray) -> Tuple[float, np.ndarray, bool]:
        """The wrench RotorPy's rotors can realise, in the order of spec §6.6 (as
        ``Allocation::ThrustPriority`` in the core): thrust clipped to the rotors' range and
        kept; then the yaw moment given up first, scaled by the largest factor in [0, 1] that
        keeps every rotor thrust in [k_eta Ω_min², k_eta Ω_max²] with the full roll and pitch
        moments (the feasible factors form an interval, which need not contain 0: some yaw
        can relieve the rotor that roll and pitch saturate; errata N15); only if no factor
        fits, yaw is dropped and roll and pitch are scaled together. Returns (thrust, moment,
        saturated). Without the rotor geometry in ``quad_params`` the wrench is returned
        unchanged."""
        if self._tm_to_f is None:
            return thrust, moment, False
        f_lo = self._k_eta * self._w_min**2
        f_hi = self._k_eta * self._w_max**2
        n = self._tm_to_f.shape[0]
        t = min(max(thrust, n * f_lo), n * f_hi)
        f0 = self._tm_to_f[:, 0] * t
        f_rp = self._tm_to_f[:, 1:3] @ moment[:2]
        f_yaw = self._tm_to_f[:, 3] * moment[2]

        def largest(base: np.ndarray, step: np.ndarray) -> Optional[float]:
            # The largest s in [0, 1] with base + s·step inside [f_lo, f_hi] rotor by rotor:
            # each rotor bounds s from below or above, and the feasible s are the
            # intersection of those intervals with [0, 1] (None when it is empty).
            lower, upper = 0.0, 1.0
            inside = bool(np.all(base >= f_lo) and np.all(base <= f_hi))
            for a, b in zip(base, step):
                if b > 0.0:
                    lower, upper = max(lower, (f_lo - a) / b), min(upper, (f_hi - a) / b)
                elif b < 0.0:
                    lower, upper = max(lower, (f_hi - a) / b), min(upper, (f_lo - a) / b)
                elif not f_lo <= a <= f_hi:
                    return None
            if inside:
                # s = 0 is feasible: only rounding could put the upper bound below it.
                return max(upper, 0.0)
            return upper if lower <= upper else None

        base = f0 + f_rp
        s_yaw = largest(base, f_yaw)
        if s_yaw is not None:
            out = np.array([moment[0], moment[1], moment[2] * s_yaw])
            return t, out, bool(s_yaw < 1.0 or t != thrust)
        # f0 (thrust alone) is feasible, so s = 0 always is.
        s_rp = largest(f0, f_rp) or 0.0
        return t, np.array([moment[0] * s_rp, moment[1] * s_rp, 0.0]), True

    def reset(self) -> None:
        """Back to the initial controller state (for a new flight)."""
        self.controller.reset()

    def measurement(self, state: Mapping[str, Any], psi_ref: float = 0.0) -> np.ndarray:
        """The paper's 12 states from a RotorPy state dict (``x``, ``v``, ``q``, ``w``); ψ is
        unwrapped to within π of ``psi_ref``."""
        x = np.asarray(state["x"], dtype=float)
        v = np.asarray(state["v"], dtype=float)
        phi, theta, psi = quat_to_euler(state["q"])
        psi += 2.0 * math.pi * round((psi_ref - psi) / (2.0 * math.pi))
        dphi, dtheta, dpsi = body_rates_to_euler_rates(phi, theta, state["w"])
        return np.array(
            [x[0], v[0], x[1], v[1], x[2], v[2], phi, dphi, theta, dtheta, psi, dpsi]
        )

    @staticmethod
    def reference(flat_output: Mapping[str, Any]) -> Dict[str, Tuple[float, float, float]]:
        """The controller's references from RotorPy's flat outputs."""
        p = np.asarray(flat_output["x"], dtype=float)
        pd = np.asarray(flat_output.get("x_dot", np.zeros(3)), dtype=float)
        pdd = np.asarray(flat_output.get("x_ddot", np.zeros(3)), dtype=float)
        r: Dict[str, Tuple[float, float, float]] = {
            k: (float(p[i]), float(pd[i]), float(pdd[i])) for i, k in enumerate(("x", "y", "z"))
        }
        r["psi"] = (
            float(flat_output.get("yaw", 0.0)),
            float(flat_output.get("yaw_dot", 0.0)),
            float(flat_output.get("yaw_ddot", 0.0)),
        )
        return r

    def update(
        self, t: float, state: Mapping[str, Any], flat_output: Mapping[str, Any]
    ) -> Dict[str, Any]:
        """RotorPy's controller call: the commands for the state at time ``t`` [s].

        Returns:
            ``cmd_thrust`` (N) and ``cmd_moment`` (N·m, body), which ``cmd_ctbm`` uses;
            ``cmd_motor_thrusts`` and ``cmd_motor_speeds`` (what RotorPy's mixer will make of
            them, before clipping); ``cmd_q`` (the attitude the loops are tracking: the
            command-filtered roll and pitch references and ψ_d); and the placeholders
            ``cmd_w`` (zeros), ``cmd_v`` (the reference velocity) and ``cmd_acc`` (the
            reference acceleration plus g), which no ``cmd_ctbm`` vehicle reads.
        """
        ref = self.reference(flat_output)
        meas = self.measurement(state, ref["psi"][0])
        u = self.controller.update(t, meas, ref)
        thrust, moment = float(u[0]), np.array(u[1:4], dtype=float)
        if self._tm_to_f is not None:
            thrust, moment, saturated = self.limit(thrust, moment)
            self.controller.set_saturated(saturated)
            f = self._tm_to_f @ np.concatenate(([thrust], moment))
            s = f / self._k_eta
            speeds = np.sign(s) * np.sqrt(np.abs(s))
        else:
            f = np.full(4, thrust / 4.0)
            speeds = np.sqrt(np.maximum(f / self._k_eta, 0.0))
        xc = self.controller.state()
        # Command-filter slots of the controller state (pmabc_core::control::state::CMD_PHI,
        # CMD_THETA): the roll and pitch references the attitude loops are tracking.
        phi_r, theta_r, psi_r = xc[23], xc[25], ref["psi"][0]
        return {
            "cmd_thrust": thrust,
            "cmd_moment": moment,
            "cmd_motor_thrusts": f,
            "cmd_motor_speeds": speeds,
            "cmd_q": _euler_to_quat(phi_r, theta_r, psi_r),
            "cmd_w": np.zeros(3),
            "cmd_v": np.asarray(flat_output.get("x_dot", np.zeros(3)), dtype=float),
            "cmd_acc": np.asarray(flat_output.get("x_ddot", np.zeros(3)), dtype=float)
            + np.array([0.0, 0.0, ROTORPY_G]),
        }

    def estimates(self) -> Dict[str, Any]:
        """The controller's adaptive estimates (see :meth:`pmabc.Controller.estimates`)."""
        return self.controller.estimates()


def _euler_to_quat(phi: float, theta: float, psi: float) -> np.ndarray:
    """Quaternion ``[i, j, k, w]`` of ``R_z(ψ) R_y(θ) R_x(φ)``."""
    cf, sf = math.cos(phi / 2), math.sin(phi / 2)
    ct, st = math.cos(theta / 2), math.sin(theta / 2)
    cp, sp = math.cos(psi / 2), math.sin(psi / 2)
    return np.array(
        [
            sf * ct * cp - cf * st * sp,
            cf * st * cp + sf * ct * sp,
            cf * ct * sp - sf * st * cp,
            cf * ct * cp + sf * st * sp,
        ]
    )


def fly(
    vehicle: Any,
    controller: Any,
    trajectory: Any,
    t_final: float,
    *,
    sim_rate: float = 100.0,
    initial_state: Optional[Mapping[str, Any]] = None,
    on_step: Optional[Callable[[float, Any], None]] = None,
) -> Dict[str, np.ndarray]:
    """A minimal RotorPy loop around ``Multirotor.step`` (what ``Environment.run`` does,
    without sensors, wind or plots), with a hook to change the vehicle between steps.

    Args:
        vehicle: a RotorPy ``Multirotor``.
        controller: any RotorPy controller (e.g. :class:`PMABCController`).
        trajectory: any RotorPy trajectory (``update(t) -> flat_output``).
        t_final: duration [s].
        sim_rate: control and integration rate [Hz].
        initial_state: the vehicle's initial state (default ``vehicle.initial_state``).
        on_step: called as ``on_step(t, vehicle)`` before each step, e.g. to call
            :func:`set_vehicle_mass`.

    Returns:
        ``time`` (N,), ``x``, ``v`` (N, 3), ``q`` (N, 4), ``w`` (N, 3), ``x_des`` (N, 3),
        ``cmd_thrust`` (N,) and ``cmd_moment`` (N, 3).
    """
    dt = 1.0 / sim_rate
    n = int(round(t_final * sim_rate))
    state = {k: np.array(v, dtype=float) for k, v in (initial_state or vehicle.initial_state).items()}
    rec: Dict[str, List[Any]] = {k: [] for k in ("time", "x", "v", "q", "w", "x_des", "cmd_thrust", "cmd_moment")}
    for i in range(n + 1):
        t = i * dt
        flat = trajectory.update(t)
        cmd = controller.update(t, state, flat)
        for k in ("x", "v", "q", "w"):
            rec[k].append(np.array(state[k], dtype=float))
        rec["time"].append(t)
        rec["x_des"].append(np.array(flat["x"], dtype=float))
        rec["cmd_thrust"].append(float(cmd["cmd_thrust"]))
        rec["cmd_moment"].append(np.array(cmd["cmd_moment"], dtype=float))
        if i == n:
            break
        if on_step is not None:
            on_step(t, vehicle)
        state = vehicle.step(state, cmd, dt)
    return {k: np.array(v) for k, v in rec.items()}
