"""pmabc.simulate and pmabc.scenario: the in-memory run is the CLI's run."""

from __future__ import annotations

import csv
import subprocess
import threading
import time
import warnings
from pathlib import Path
from typing import Dict

import numpy as np
import pytest

import pmabc


def _read_csv(path: Path) -> Dict[str, np.ndarray]:
    with open(path, newline="") as f:
        r = csv.reader(f)
        header = next(r)
        rows = [[float(v) for v in row] for row in r]
    a = np.array(rows, dtype=float)
    return {name: a[:, i] for i, name in enumerate(header)}


def _bits_equal(a: np.ndarray, b: np.ndarray) -> bool:
    """Bit-for-bit equality, NaN only where the other has NaN (any NaN payload)."""
    if a.shape != b.shape:
        return False
    na, nb = np.isnan(a), np.isnan(b)
    return bool(np.array_equal(na, nb) and np.array_equal(a[~na].view(np.uint64), b[~nb].view(np.uint64)))


def test_s1_matches_the_cli_csv_bit_for_bit(pmabc_cli: Path, tmp_path: Path) -> None:
    # GIVEN the CLI's timeseries.csv of S1 (written in shortest round-trip form)
    subprocess.run([str(pmabc_cli), "run", "S1", "--out", str(tmp_path)], check=True, capture_output=True)
    cli = _read_csv(tmp_path / "timeseries.csv")
    # WHEN the same scenario runs in memory
    out = pmabc.simulate("S1")
    # THEN every column is the same, in the same order, to the last bit
    assert tuple(cli) == pmabc.COLUMNS
    assert len(cli["t"]) == 10001
    bad = [c for c in pmabc.COLUMNS if not _bits_equal(cli[c], out[c])]
    assert bad == []
    # and the summary is the CLI's summary.json (bar the wall-clock fields)
    import json

    with open(tmp_path / "summary.json") as f:
        s_cli = json.load(f)
    s_py = out["summary"]
    for k in ("wall_time_s", "steps_per_s"):
        s_cli.pop(k), s_py.pop(k)
    assert s_py == s_cli


def test_every_accepted_form_gives_the_same_run(tmp_path: Path) -> None:
    ref = pmabc.simulate("S0", duration=0.5)
    d = pmabc.scenario("S0")
    p = tmp_path / "s0.toml"
    p.write_text(pmabc._native.builtin_source("S0") or "")
    for form in (d, p, str(p), p.read_text(), "s0"):
        out = pmabc.simulate(form, duration=0.5)
        assert all(_bits_equal(ref[c], out[c]) for c in pmabc.COLUMNS), type(form)
    # an explicit scenario pins every inherited value and still gives the same run
    out = pmabc.simulate(pmabc.scenario("S0", explicit=True), duration=0.5)
    assert all(_bits_equal(ref[c], out[c]) for c in pmabc.COLUMNS)


def test_dict_edits_take_effect_and_overrides_apply() -> None:
    d = pmabc.scenario("S0")
    d["duration"] = 0.3
    out = pmabc.simulate(d, log_every=100)
    assert out["t"][-1] == pytest.approx(0.3)
    assert np.allclose(np.diff(out["t"]), 100 * d["dt"])
    assert out["summary"]["controller"] == "pmabc/abc"
    out = pmabc.simulate("S0", preset="practical", duration=0.2)
    assert out["summary"]["controller"] == "pmabc/practical"


def test_a_sensor_group_on_its_own_clock_from_a_dict() -> None:
    # GIVEN S2 (the position loop) whose position fix is sampled at 10 Hz, one sample late
    d = pmabc.scenario("S2")
    d["sensors"] = {"position": {"sample_hz": 10.0, "latency": 1}}
    out = pmabc.simulate(d, duration=1.0)
    clean = pmabc.simulate("S2", duration=1.0)
    # THEN it flies, and the late fix moves the vehicle off the clean flight
    assert out["summary"]["status"]["ok"], out["summary"]["status"]
    assert not np.array_equal(out["x"], clean["x"])
    # and a group latency without the group's clock is refused, naming the key
    d["sensors"] = {"position": {"latency": 1}}
    with pytest.raises(pmabc.ScenarioError, match=r"sensors\.position\.latency"):
        pmabc.simulate(d, duration=1.0)


def test_the_law_as_flight_code_from_a_dict() -> None:
    # GIVEN S1 with its law run as 500 Hz flight code (one evaluation and one Euler step of
    # its state per 2 ms period, docs/scenarios.md "Flight code"), logged every 1 ms
    d = pmabc.scenario("S1")
    d["sensors"] = {"rate_hz": 500.0, "update": "discrete"}
    out = pmabc.simulate(d, duration=1.0)
    sampled = pmabc.simulate({**d, "sensors": {"rate_hz": 500.0}}, duration=1.0)
    # THEN it flies, the command changes only at the 2 ms samples (every other log row)
    assert out["summary"]["status"]["ok"], out["summary"]["status"]
    u = np.stack([out[f"u{i}"] for i in range(1, 5)], axis=1)
    moved = np.any(u[1:] != u[:-1], axis=1)
    assert not moved[0::2].any() and moved[1::2].sum() > 450
    # and it is another system than the sampled continuous-time law (Euler on its state)
    assert not np.array_equal(out["x"], sampled["x"])
    # and flight code without a loop rate is refused, naming the key
    d["sensors"] = {"update": "discrete"}
    with pytest.raises(pmabc.ScenarioError, match=r"sensors\.update"):
        pmabc.simulate(d, duration=1.0)


def test_the_python_controller_in_a_numpy_loop_flies_as_the_simulators_flight_code() -> None:
    # GIVEN S0 (no disturbances or events) under `practical` as 1 kHz flight code in the
    # simulator, and the same flight written here in numpy from the package's parts:
    # pmabc.Controller (the core's Discrete<Pmabc>; max_step = the period, so one Euler step
    # of its state per update) and pmabc.Plant.derivative under an RK4 at dt written here,
    # with S0's references (a quintic climb, three sines) computed here too
    d = pmabc.scenario("S0")
    d["controller"]["preset"] = "practical"
    d["sensors"] = {"rate_hz": 1000.0, "update": "discrete"}
    d["log_every"] = 1
    out = pmabc.simulate(d, duration=0.3)
    assert out["summary"]["status"]["ok"], out["summary"]["status"]
    dt, m = 1e-4, 10
    ctl = pmabc.Controller("practical", max_step=m * dt)
    plant = pmabc.Plant()

    def sine(t: float, a: float, w: float) -> tuple:
        return (a * np.sin(w * t), a * w * np.cos(w * t), -a * w * w * np.sin(w * t))

    def reference(t: float) -> dict:
        tau, big_t = t / 1.5, 1.5  # z: 0 → 2 m over 1.5 s, s(τ) = 10τ³ − 15τ⁴ + 6τ⁵
        z = 2.0 * (10 * tau**3 - 15 * tau**4 + 6 * tau**5)
        vz = 2.0 * (30 * tau**2 - 60 * tau**3 + 30 * tau**4) / big_t
        az = 2.0 * (60 * tau - 180 * tau**2 + 120 * tau**3) / big_t**2
        return {
            "z": (z, vz, az),
            "phi": sine(t, 0.2, np.pi),
            "theta": sine(t, 0.2, 0.8 * np.pi),
            "psi": sine(t, 0.3, 2.0 * np.pi / 3.0),
        }

    names = ["x", "vx", "y", "vy", "z", "vz", "phi", "dphi", "theta", "dtheta", "psi", "dpsi"]
    sim = np.stack([out[n] for n in names], axis=1)
    x = sim[0].copy()
    mine = [x.copy()]
    for j in range(300):
        u = ctl.update(j * m * dt, x, reference(j * m * dt))
        for _ in range(m):
            f = lambda y: plant.derivative(0.0, y, u)  # noqa: E731
            k1 = f(x)
            k2 = f(x + dt / 2 * k1)
            k3 = f(x + dt / 2 * k2)
            k4 = f(x + dt * k3)
            x = x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
            mine.append(x.copy())
    # THEN the two flights are one, to rounding (1e-15 measured)
    gap = np.max(np.abs(np.array(mine) - sim))
    assert gap < 1e-12, gap
    # and the flight is not trivial: the attitude follows the 0.2 rad sines
    assert np.max(np.abs(sim[:, 6])) > 0.1


def test_rejections_name_the_key_path() -> None:
    d = pmabc.scenario("S0")
    d["vehicle"]["m_o"] = -1.0
    with pytest.raises(pmabc.ScenarioError, match=r"vehicle\.m_o = -1 is not allowed"):
        pmabc.simulate(d)
    with pytest.raises(pmabc.ScenarioError, match="unknown field"):
        pmabc.simulate({"name": "x", "durration": 1.0})
    with pytest.raises(pmabc.ScenarioError, match="neither a scenario file"):
        pmabc.simulate("S9")
    with pytest.raises(ValueError, match="unknown preset"):
        pmabc.simulate("S0", preset="fastest")


def test_the_gil_is_released_while_rust_runs() -> None:
    # GIVEN a simulation running in a thread
    result: Dict[str, float] = {}

    def work() -> None:
        t0 = time.perf_counter()
        pmabc.simulate("S1")
        result["t0"], result["t1"] = t0, time.perf_counter()

    th = threading.Thread(target=work)
    # WHEN the main thread keeps executing Python bytecode meanwhile
    stamps = []
    th.start()
    while th.is_alive():
        stamps.append(time.perf_counter())
    th.join()
    # THEN it was never blocked for the length of the run: with the GIL held, one gap would
    # span the whole simulation.
    run = result["t1"] - result["t0"]
    inside = [s for s in stamps if result["t0"] <= s <= result["t1"]]
    gaps = np.diff([result["t0"], *inside, result["t1"]])
    assert run > 0.05
    assert len(inside) > 100
    assert gaps.max() < 0.5 * run


def test_the_readme_example_runs(repo: Path) -> None:
    text = (repo / "README.md").read_text()
    block = text.split("## Python", 1)[1].split("```python\n", 1)[1].split("```", 1)[0]
    env: Dict[str, object] = {}
    exec(compile(block, "README.md", "exec"), env)  # noqa: S102 - the repository's own README
    assert list(env["u"]) == [pytest.approx(1.5 * 9.8), 0.0, 0.0, 0.0]  # type: ignore[call-overload]


def test_controller_selects_the_baselines_as_the_cli_does() -> None:
    # GIVEN the realism scenario S6 (PMABC practical with one switch changed,
    # omega_phi_eval = "measured", hence the label "pmabc/custom"), flown 0.5 s.
    for name, label in [("pid", "pid"), ("SE3", "se3"), ("pmabc", "pmabc/custom")]:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            out = pmabc.simulate("S6", duration=0.5, controller=name)
        notes = [str(w.message) for w in caught]
        # THEN the summary names the law that flew, as `pmabc run S6 --controller NAME` does,
        assert out["summary"]["controller"] == label
        # and switching away from PMABC says which of the file's settings were dropped.
        dropped = any("do not apply and are dropped" in n for n in notes)
        assert dropped == (name != "pmabc"), notes
        assert out["summary"]["status"]["kind"] == "ok"
    with pytest.raises(ValueError, match="allowed: pmabc, pid, se3"):
        pmabc.simulate("S6", controller="lqr")
    with pytest.raises(pmabc.ScenarioError, match="cannot be combined with --controller pid"):
        pmabc.simulate("S6", controller="pid", preset="abc")


def test_a_stop_the_step_caused_is_flagged_in_the_summary():
    # GIVEN S1 started 0.09 rad off in roll, which outruns RK4 at the spec's 1e-4 s
    # (docs/scenarios.md, "Was it the step?"),
    d = pmabc.scenario("S1")
    d.setdefault("initial", {})["phi"] = -0.09
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the --duration note on the dropped events
        out = pmabc.simulate(d, duration=0.05)
    status = out["summary"]["status"]
    # THEN the flight stops, and its check at a quarter of the step flies past the stop,
    assert status["kind"] == "over_spin"
    check = status["step_check"]
    assert check["verdict"] == "step_size" and check["status"] == "ok"
    assert check["dt"] == 2.5e-5
    # while the completed flight from S1's own start has no check.
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        ok = pmabc.simulate("S1", duration=0.05)
    assert ok["summary"]["status"]["step_check"] is None
