"""pmabc.Plant: invariants of the paper's equations of motion (eq. (1)/(3), E1 corrected)."""

from __future__ import annotations

import numpy as np
import pytest

import pmabc

TABLE1 = pmabc.Plant().params


def test_hover_is_an_equilibrium_anywhere_at_any_yaw() -> None:
    # GIVEN level attitude at rest, anywhere, at any heading, with or without payload
    for m_p, pos, psi in ((0.0, (0.0, 0.0, 0.0), 0.0), (0.7, (3.0, -2.0, 5.0), 2.5)):
        p = pmabc.Plant(m_p=m_p)
        x = np.zeros(12)
        x[[0, 2, 4]] = pos
        x[10] = psi
        # WHEN the thrust equals the weight and the torques are zero
        u = [p.mass * p.params["g"], 0.0, 0.0, 0.0]
        # THEN nothing changes
        assert np.allclose(p.derivative(0.0, x, u), 0.0, atol=1e-12)


def test_free_fall_accelerates_at_minus_g_whatever_the_attitude() -> None:
    rng = np.random.default_rng(1)
    for g in (9.8, 9.81):
        p = pmabc.Plant({"g": g})
        x = rng.uniform(-1, 1, 12)
        x[[7, 9, 11]] = 0.0  # no body rates: no gyroscopic coupling
        d = p.derivative(0.0, x, [0.0, 0.0, 0.0, 0.0], omega_phi=0.0)
        # positions integrate velocities, angles integrate rates
        assert np.array_equal(d[[0, 2, 4, 6, 8, 10]], x[[1, 3, 5, 7, 9, 11]])
        assert list(d[[1, 3]]) == [0.0, 0.0]
        assert d[5] == -g
        assert list(d[[7, 9, 11]]) == [0.0, 0.0, 0.0]


def test_thrust_points_along_body_z_with_the_corrected_y_sign() -> None:
    p = pmabc.Plant()
    m, g = p.mass, p.params["g"]
    for phi, theta, psi in ((0.3, 0.0, 0.0), (0.0, 0.2, 0.0), (0.2, -0.3, 1.1)):
        x = np.zeros(12)
        x[[6, 8, 10]] = phi, theta, psi
        u1 = 20.0
        d = p.derivative(0.0, x, [u1, 0, 0, 0])
        sf, cf, st, ct, sp, cp = np.sin(phi), np.cos(phi), np.sin(theta), np.cos(theta), np.sin(psi), np.cos(psi)
        e = np.array([st * cf * cp + sf * sp, st * cf * sp - sf * cp, ct * cf])
        assert np.allclose(d[[1, 3, 5]], u1 / m * e - [0, 0, g], atol=1e-12)
        assert np.linalg.norm(e) == pytest.approx(1.0)
    # positive roll tips the thrust towards −y (ÿ = −(U₁/m) S_φ at θ = ψ = 0)
    x = np.zeros(12)
    x[6] = 0.1
    assert p.derivative(0.0, x, [m * g, 0, 0, 0])[3] < 0.0
    # the printed sign (E1) is still available
    assert pmabc.Plant(y_accel="paper").derivative(0.0, x, [m * g, 0, 0, 0])[3] > 0.0


def test_torques_and_disturbances_enter_as_documented() -> None:
    p = pmabc.Plant()
    ix, iy, iz = (TABLE1[k] for k in ("ix", "iy", "iz"))
    x = np.zeros(12)
    d = p.derivative(0.0, x, [0.0, 0.01, -0.02, 0.03], omega_phi=0.0)
    assert np.allclose(d[[7, 9, 11]], [0.01 / ix, -0.02 / iy, 0.03 / iz])
    d = p.derivative(
        0.0,
        x,
        [0.0, 0.0, 0.0, 0.0],
        {"rho": [1.0, 2.0, 3.0], "recoil": [0.5, 0.25], "force": [1.5, 0.0, 0.0], "torque": [0, 0, 0.01]},
        omega_phi=0.0,
    )
    assert np.allclose(d[[7, 9, 11]], [0.5, 1.75, 3.0 + 0.01 / iz])
    assert d[1] == pytest.approx(1.5 / p.mass)
    with pytest.raises(ValueError, match="unknown disturbances"):
        p.derivative(0.0, x, [0, 0, 0, 0], {"wind": [1, 0, 0]})
    with pytest.raises(ValueError, match="m_o = -1 is not allowed"):
        pmabc.Plant({"m_o": -1.0})


def test_translational_model_matches_rotorpy() -> None:
    """An independent rigid-body model: RotorPy's Multirotor (aero off) at a random attitude
    and thrust has the same translational acceleration as the paper's plant."""
    pytest.importorskip("rotorpy")
    from rotorpy.vehicles.hummingbird_params import quad_params
    from rotorpy.vehicles.multirotor import Multirotor
    from scipy.spatial.transform import Rotation

    from pmabc.rotorpy import nominal_model

    veh = Multirotor(quad_params, control_abstraction="cmd_ctbm", aero=False)
    p = pmabc.Plant(nominal_model(quad_params))
    phi, theta, psi = 0.2, -0.15, 0.8
    q = Rotation.from_euler("ZYX", [psi, theta, phi]).as_quat()
    w_hover = np.sqrt(quad_params["mass"] * 9.81 / (4 * quad_params["k_eta"]))
    speeds = np.full(4, 1.1 * w_hover)  # 21 % above hover thrust, no torque
    state = {"x": np.zeros(3), "v": np.zeros(3), "q": q, "w": np.zeros(3), "wind": np.zeros(3), "rotor_speeds": speeds}
    v_dot = veh.statedot(state, {"cmd_thrust": 4 * quad_params["k_eta"] * speeds[0] ** 2, "cmd_moment": np.zeros(3)}, 0.01)["vdot"]
    x = np.zeros(12)
    x[[6, 8, 10]] = phi, theta, psi
    d = p.derivative(0.0, x, [4 * quad_params["k_eta"] * speeds[0] ** 2, 0, 0, 0])
    assert np.allclose(d[[1, 3, 5]], v_dot, atol=1e-12)
