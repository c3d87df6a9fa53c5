"""pmabc.sweep and pmabc.ray.sweep: the same rows, locally and on Ray."""

from __future__ import annotations

from pathlib import Path
from typing import Any, Dict

import numpy as np
import pytest

import pmabc

SWEEP: Dict[str, Any] = {
    "name": "pytest",
    "base": "S0",
    "runs": 20,
    "seed": 11,
    "param": [
        {"key": "initial.phi", "dist": {"kind": "uniform", "lo": -0.1, "hi": 0.1}},
        {"key": "controller.model.ix", "mode": "scale", "dist": {"kind": "normal", "mean": 1.0, "std": 0.05}},
        {"key": "controller.preset", "dist": {"kind": "choice", "values": ["abc", "practical"]}},
        {"key": "duration", "dist": {"kind": "choice", "values": [1.0]}},
    ],
}


def _sorted_lines(path: Path) -> list:
    lines = path.read_text().splitlines()
    return [lines[0]] + sorted(lines[1:], key=lambda l: int(l.split(",")[0]))


def test_local_sweep_returns_the_table(tmp_path: Path) -> None:
    res = pmabc.sweep(SWEEP, out=tmp_path, jobs=2)
    assert list(res["run"]) == list(range(20))
    assert set(res["status"]) <= {"ok", "attitude_limit", "diverged", "thrust_nonpositive", "over_spin", "fly_away"}
    assert set(res["controller.preset"]) <= {"abc", "practical"}
    assert np.all(np.abs(res["initial.phi"]) <= 0.1)
    assert res["summary"]["runs"] == 20 and res["summary"]["executed"] == 20
    assert (tmp_path / "runs.csv").is_file() and res["dir"] == str(tmp_path)
    # the seeds are full u64 values: kept exactly as written, not rounded through float64
    written = {int(l.split(",")[0]): int(l.split(",")[1]) for l in _sorted_lines(tmp_path / "runs.csv")[1:]}
    assert res["seed"].dtype == np.uint64
    assert [int(s) for s in res["seed"]] == [written[i] for i in range(20)]
    assert any(s > 2**53 for s in written.values())
    if "frame" in res:
        assert list(res["frame"]["run"]) == list(range(20))
    # the rows depend on (seed, run id) only, not on the thread count
    again = pmabc.sweep(SWEEP, out=tmp_path / "one", jobs=1)
    assert _sorted_lines(tmp_path / "one" / "runs.csv") == _sorted_lines(tmp_path / "runs.csv")
    assert np.array_equal(again["rms_phi"], res["rms_phi"], equal_nan=True)


def test_ray_sweep_on_a_local_two_cpu_ray_equals_the_local_sweep(tmp_path: Path) -> None:
    pytest.importorskip("ray")
    import pmabc.ray

    local = pmabc.sweep(SWEEP, out=tmp_path / "local", jobs=2)
    # chunks of 3 (7 tasks, the last one short) on a fresh local Ray with 2 CPUs
    dist = pmabc.ray.sweep(SWEEP, chunk=3, out=tmp_path / "ray", num_cpus=2)
    ray_lines = (tmp_path / "ray" / "runs.csv").read_text().splitlines()
    assert ray_lines == _sorted_lines(tmp_path / "local" / "runs.csv")  # byte for byte, sorted by id
    assert len(ray_lines) == 21
    s_local, s_ray = local["summary"], dist["summary"]
    for k in ("status", "step_check", "refined", "success_rate", "percentiles", "runs"):
        assert s_ray[k] == s_local[k]
    assert s_ray["executed"] == 20


def test_sweep_errors_are_reported() -> None:
    bad = dict(SWEEP, param=[{"key": "vehicle.nope", "dist": {"kind": "uniform", "lo": 0, "hi": 1}}])
    with pytest.raises(pmabc.ScenarioError, match="vehicle.nope|nope"):
        pmabc.sweep(bad)
    with pytest.raises(pmabc.ScenarioError, match="runs = 0"):
        pmabc.sweep(dict(SWEEP, runs=0))


#: S1 0.09 rad off in roll outruns RK4 at its 1e-4 s and stops within a millisecond, while
#: the same flight at 2.5e-5 s completes (crates/pmabc-sim/tests/step_check.rs).
ROLLED: Dict[str, Any] = {
    "base": "S1",
    "runs": 6,
    "seed": 3,
    "refine": 1,
    "fixed": [
        {"key": "duration", "value": 0.05},
        {"key": "events.payload[0].t", "value": 0.02},
        {"key": "events.payload[1].t", "value": 0.04},
        {"key": "disturbances.recoil[0].t0", "value": 0.03},
    ],
    "param": [{"key": "initial.phi", "dist": {"kind": "choice", "values": [-0.09, 0.0]}}],
}


def test_refine_flies_step_size_stops_again_at_a_quarter_step(tmp_path: Path) -> None:
    # With refine = 1 the rolled runs are flown again at dt/4 and complete; the others keep dt.
    rolled = ROLLED
    res = pmabc.sweep(rolled, out=tmp_path)
    assert list(res["status"]) == ["ok"] * 6
    rolled_runs = res["initial.phi"] == -0.09
    assert 0 < rolled_runs.sum() < 6
    assert np.array_equal(res["refinements"], np.where(rolled_runs, 1.0, 0.0))
    assert np.array_equal(res["dt_flown"], np.where(rolled_runs, 2.5e-5, 1e-4))
    assert res["summary"]["refined"] == {"1": int(rolled_runs.sum())}


def test_ray_sweep_refines_as_the_local_sweep_does(tmp_path: Path) -> None:
    # The Ray workers fly each row through SweepSpec::run_rows, which must refine as the
    # local sweep does: the same rows byte for byte, refined ones included.
    pytest.importorskip("ray")
    import pmabc.ray

    local = pmabc.sweep(ROLLED, out=tmp_path / "local", jobs=2)
    # The Ray sweep goes into a directory that holds another sweep (another seed): it
    # replaces it, as `pmabc sweep` without --resume does, and the directory is then this
    # sweep's (a local resume finds every run done).
    pmabc.sweep(dict(ROLLED, seed=4), out=tmp_path / "ray", jobs=2)
    dist = pmabc.ray.sweep(ROLLED, chunk=4, out=tmp_path / "ray", num_cpus=2)
    ray_lines = (tmp_path / "ray" / "runs.csv").read_text().splitlines()
    assert ray_lines == _sorted_lines(tmp_path / "local" / "runs.csv")
    assert 0 < int(local["refinements"].sum()) < 6
    assert dist["summary"]["refined"] == local["summary"]["refined"] != {}
    again = pmabc.sweep(ROLLED, out=tmp_path / "ray", resume=True)
    assert again["summary"]["executed"] == 0 and again["summary"]["resumed"] == 6
