"""pmabc.rotorpy: PMABC flying RotorPy's Hummingbird."""

from __future__ import annotations

import numpy as np
import pytest

rotorpy = pytest.importorskip("rotorpy")

from rotorpy.environments import Environment  # noqa: E402
from rotorpy.trajectories.circular_traj import ThreeDCircularTraj  # noqa: E402
from rotorpy.trajectories.hover_traj import HoverTraj  # noqa: E402
from rotorpy.vehicles.hummingbird_params import quad_params  # noqa: E402
from rotorpy.vehicles.multirotor import Multirotor  # noqa: E402
from scipy.spatial.transform import Rotation  # noqa: E402

from pmabc.rotorpy import (  # noqa: E402
    PMABCController,
    body_rates_to_euler_rates,
    fly,
    nominal_model,
    quat_to_euler,
    set_vehicle_mass,
)

HOVER_SPEED = float(np.sqrt(quad_params["mass"] * 9.81 / (4 * quad_params["k_eta"])))


def _state(x, v=np.zeros(3)):
    return {
        "x": np.asarray(x, dtype=float),
        "v": np.asarray(v, dtype=float),
        "q": np.array([0.0, 0.0, 0.0, 1.0]),
        "w": np.zeros(3),
        "wind": np.zeros(3),
        "rotor_speeds": np.full(4, HOVER_SPEED),
    }


def test_quaternion_and_rates_follow_the_zyx_convention() -> None:
    rng = np.random.default_rng(3)
    for _ in range(20):
        phi, theta, psi = rng.uniform(-1.2, 1.2), rng.uniform(-1.2, 1.2), rng.uniform(-3, 3)
        q = Rotation.from_euler("ZYX", [psi, theta, phi]).as_quat()  # [i, j, k, w]
        assert np.allclose(quat_to_euler(q), (phi, theta, psi), atol=1e-12)
        # Euler-angle rates: the numerical derivative along q(t) for a body rate w
        w = rng.normal(size=3)
        h = 1e-7
        q1 = (Rotation.from_quat(q) * Rotation.from_rotvec(w * h)).as_quat()
        num = (np.array(quat_to_euler(q1)) - (phi, theta, psi)) / h
        assert np.allclose(body_rates_to_euler_rates(phi, theta, w), num, atol=1e-5)


def test_nominal_model_comes_from_quad_params() -> None:
    m = nominal_model(quad_params)
    assert (m["m_o"], m["ix"], m["iy"], m["iz"], m["g"], m["i_m"]) == (0.5, 3.65e-3, 3.68e-3, 7.03e-3, 9.81, 0.0)
    assert m["k"] == quad_params["k_eta"] and m["b"] == quad_params["k_m"]
    assert m["l"] == pytest.approx(0.17)
    assert m["omega_max"] == quad_params["rotor_speed_max"]
    with pytest.raises(ValueError, match="no oracle"):
        PMABCController(quad_params, preset="corrected")


def test_hummingbird_follows_the_circle_within_10_cm_rms() -> None:
    # GIVEN RotorPy's Hummingbird on its circular trajectory (radius 1 m, 0.2 Hz), starting on it
    traj = ThreeDCircularTraj()
    f0 = traj.update(0.0)
    vehicle = Multirotor(quad_params, initial_state=_state(f0["x"], f0["x_dot"]), control_abstraction="cmd_ctbm")
    controller = PMABCController(quad_params)
    # WHEN RotorPy's own Environment flies it for 10 s at 100 Hz
    result = Environment(vehicle=vehicle, controller=controller, trajectory=traj, sim_rate=100).run(
        t_final=10, terminate=False
    )
    # THEN it completes, with a position RMS error under 0.1 m
    assert result["exit"].name == "TIMEOUT"
    err = np.linalg.norm(result["state"]["x"] - result["flat"]["x"], axis=1)
    rms = float(np.sqrt(np.mean(err**2)))
    print(f"circle: position RMS error {rms:.4f} m, max {err.max():.4f} m")
    assert rms < 0.1
    # and it learned the inertia it was never told (estimates start at 0)
    b = controller.estimates()["beta_phi"]
    assert b[0] == pytest.approx(quad_params["Ixx"], rel=0.3)


def test_hummingbird_hovers_through_a_30_percent_payload() -> None:
    # GIVEN a hover at (0, 0, 1) m, the vehicle's mass raised by 30 % at t = 2 s
    vehicle = Multirotor(quad_params, initial_state=_state([0.0, 0.0, 1.0]), control_abstraction="cmd_ctbm")
    controller = PMABCController(quad_params)
    m0 = quad_params["mass"]
    mass_hat = []

    def payload(t: float, v) -> None:
        if abs(t - 2.0) < 1e-9:
            set_vehicle_mass(v, 1.3 * m0)
        mass_hat.append(controller.estimates()["mass"])

    r = fly(vehicle, controller, HoverTraj(x0=np.array([0.0, 0.0, 1.0])), 10.0, on_step=payload)
    assert vehicle.mass == pytest.approx(1.3 * m0)
    e = r["x"] - r["x_des"]
    t = r["time"]
    dip = float(np.abs(e[t >= 2.0, 2]).max())
    print(f"payload: max altitude error {dip * 1000:.1f} mm, final error {np.linalg.norm(e[-1]):.2e} m, m_hat {mass_hat[-1]:.4f} kg")
    # THEN the altitude dips by less than 5 cm, recovers to within 2 mm after 3 s, and the
    # mass estimate converges to the new mass
    assert dip < 0.05
    assert np.abs(e[t >= 5.0]).max() < 2e-3
    assert mass_hat[-1] == pytest.approx(1.3 * m0, rel=0.02)
    assert mass_hat[150] == pytest.approx(m0, rel=0.02)  # before the pick-up


def test_returns_the_keys_rotorpy_reads() -> None:
    c = PMABCController(quad_params)
    flat = HoverTraj(x0=np.array([0.0, 0.0, 1.0])).update(0.0)
    out = c.update(0.0, _state([0.0, 0.0, 1.0]), flat)
    for k in ("cmd_thrust", "cmd_moment", "cmd_q", "cmd_motor_speeds", "cmd_motor_thrusts", "cmd_w", "cmd_v", "cmd_acc"):
        assert k in out
    assert out["cmd_thrust"] == pytest.approx(quad_params["mass"] * 9.81)
    assert np.allclose(out["cmd_motor_speeds"], HOVER_SPEED)
    assert np.allclose(out["cmd_q"], [0, 0, 0, 1])


def test_the_wrench_handed_to_rotorpy_is_realisable() -> None:
    c = PMABCController(quad_params)
    veh = Multirotor(quad_params, control_abstraction="cmd_ctbm")
    f_hi = quad_params["k_eta"] * quad_params["rotor_speed_max"] ** 2
    # a feasible wrench passes unchanged
    t, m, sat = c.limit(5.0, np.array([0.05, -0.05, 0.01]))
    assert (t, list(m), sat) == (5.0, [0.05, -0.05, 0.01], False)
    def realisable_with_one_rotor_at_a_bound(t, m):
        f = veh.TM_to_f @ np.concatenate(([t], m))
        assert f.min() >= -1e-12 and f.max() <= f_hi + 1e-9
        assert min(abs(f.min()), abs(f.max() - f_hi)) < 1e-9

    # spec §6.6: yaw is given up first. Roll and pitch that fit are kept whole and the yaw
    # moment is scaled to the largest realisable fraction …
    yaw_heavy = np.array([0.05, -0.05, 1.0])
    t, m, sat = c.limit(5.0, yaw_heavy)
    assert sat and t == 5.0 and list(m[:2]) == [0.05, -0.05] and 0.0 < m[2] < 1.0
    realisable_with_one_rotor_at_a_bound(t, m)
    # … also where roll and pitch do not fit with zero yaw but do with some (the realisable
    # yaw fractions need not include 0: here the yaw moment relieves the rotor that roll and
    # pitch saturate; errata N15) …
    relieved = np.array([-0.17, 0.47, 0.127])
    f0 = veh.TM_to_f @ np.array([5.0, -0.17, 0.47, 0.0])
    assert f0.min() < 0.0 or f0.max() > f_hi  # not realisable without yaw
    t, m, sat = c.limit(5.0, relieved)
    assert sat and t == 5.0 and list(m[:2]) == [-0.17, 0.47] and 0.0 < m[2] < 0.127
    realisable_with_one_rotor_at_a_bound(t, m)
    # … and roll and pitch that fit with no yaw fraction drop yaw and keep their direction, at
    # the largest realisable scale
    big = np.array([2.0, -2.6, 0.1])
    t, m, sat = c.limit(5.0, big)
    assert sat and t == 5.0 and m[2] == 0.0
    assert np.allclose(m[:2] / np.linalg.norm(m[:2]), big[:2] / np.linalg.norm(big[:2]))
    realisable_with_one_rotor_at_a_bound(t, m)
    # thrust beyond the rotors' range is clipped
    assert c.limit(1e3, np.zeros(3))[0] == pytest.approx(4 * f_hi)


@pytest.mark.parametrize(
    "offset, yaw, q_euler, w",
    [
        ((0.1, -0.1), 0.0, (0.0, 0.0), (0.0, 0.0, 0.0)),  # smallest diagonal step
        ((1.0, -1.0), 1.0, (0.0, 0.0), (0.0, 0.0, 0.0)),  # large diagonal step, yawed
        ((0.0, 0.0), 0.0, (0.3, -0.2), (1.0, -1.0, 0.5)),  # tilted start with body rates
    ],
)
def test_hummingbird_recovers_from_combined_roll_and_pitch(offset, yaw, q_euler, w) -> None:
    # GIVEN a hover reference at (0, 0, 1) m with yaw ψ_d, and a start displaced along the
    # diagonal (so the position loop asks for roll and pitch at once), or tilted and spinning
    x0 = _state([offset[0], offset[1], 1.0])
    x0["q"] = Rotation.from_euler("ZYX", [yaw, q_euler[1], q_euler[0]]).as_quat()
    x0["w"] = np.array(w, dtype=float)

    class Yaw(HoverTraj):
        def update(self, t):  # noqa: D401
            f = super().update(t)
            f["yaw"] = yaw
            return f

    vehicle = Multirotor(quad_params, initial_state=x0, control_abstraction="cmd_ctbm")
    r = fly(vehicle, PMABCController(quad_params), Yaw(x0=np.array([0.0, 0.0, 1.0])), 6.0, initial_state=x0)
    e = np.linalg.norm(r["x"] - r["x_des"], axis=1)
    print(f"offset {offset}, yaw {yaw}, tilt {q_euler}: max error {e.max():.3f} m, final {e[-1]:.2e} m")
    # THEN it returns to the hover point (RotorPy's SE3 controller does on every such case)
    assert np.all(np.isfinite(r["x"]))
    assert e[-1] < 0.05
    assert e.max() < 2.0
