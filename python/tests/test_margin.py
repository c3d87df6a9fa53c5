"""pmabc.margin: the search of ``pmabc margin`` from Python, against a margin known from one
flight, and the refusal of a bad file."""

from __future__ import annotations

from pathlib import Path
from typing import Any, Dict

import numpy as np
import pytest

import pmabc

# The smallest body-rate limit S1 (1 s: the shot at 0.4 s, no payload) survives under
# `corrected`: `limits.rate` stops a flight whose |body rate| exceeds it and changes nothing
# else, so that limit is the flight's peak body rate.
MARGIN: Dict[str, Any] = {
    "base": "S1",
    "key": "limits.rate",
    "lo": 0.5,
    "hi": 100.0,
    "tol": 1e-3,
    "criterion": "completed",
    "controllers": ["corrected"],
    "fixed": [{"key": "duration", "value": 1.0}, {"key": "events.payload", "value": []}],
}


def test_the_bracket_holds_the_flights_peak_rate(tmp_path: Path) -> None:
    scenario = pmabc.scenario("S1")
    scenario["duration"] = 1.0
    scenario["events"]["payload"] = []
    flight = pmabc.simulate(scenario, log_every=1)
    peak = max(float(np.max(np.abs(flight[c]))) for c in ("dphi", "dtheta", "dpsi"))
    res = pmabc.margin(MARGIN, out=tmp_path, jobs=2)
    m = res["summary"]["controllers"][0]
    assert m["verdict"] == "bracketed"
    # lo fails and hi survives: the margin is a smallest value, failed < peak <= survived
    # (the CSV log's shortest round-trip digits are the exact doubles).
    assert m["failed"] < peak <= m["survived"] and m["survived"] - m["failed"] <= 1e-3
    assert len(res["value"]) == m["evaluations"] == (tmp_path / "margin.csv").read_text().count("\n") - 1
    assert res["survived"].dtype == bool and set(res["controller"]) == {"corrected"}
    assert set(res["status"][~res["survived"]]) == {"over_spin"}


def test_a_bad_file_is_refused_before_anything_is_written(tmp_path: Path) -> None:
    out = tmp_path / "out"
    with pytest.raises(pmabc.ScenarioError, match=r"points = 0"):
        pmabc.margin({**MARGIN, "points": 0}, out=out)
    assert not out.exists()


def test_jobs_below_one_are_refused_as_on_the_command_line(tmp_path: Path) -> None:
    for run in (pmabc.margin, pmabc.sweep):
        arg = MARGIN if run is pmabc.margin else {"base": "S0", "runs": 1}
        with pytest.raises(pmabc.ScenarioError, match=r"jobs = 0 is not allowed"):
            run(arg, out=tmp_path / "out", jobs=0)
    assert not (tmp_path / "out").exists()


def test_a_campaign_brackets_each_runs_own_peak_rate(tmp_path: Path) -> None:
    # Run i flies S1 with run i's draw of the shot's severity (and run i's seed): its
    # smallest surviving rate limit is the peak rate of that flight, flown here with the
    # severity read from margins.csv.
    campaign = {
        **MARGIN,
        "runs": 3,
        "seed": 9,
        "param": [
            {
                "key": "disturbances.recoil[0].severity",
                "dist": {"kind": "uniform", "lo": 0.2, "hi": 1.5},
            }
        ],
    }
    res = pmabc.margin(campaign, out=tmp_path, jobs=2)
    table = res["margins"]
    assert list(table["run"]) == [0, 1, 2] and table["seed"].dtype == np.uint64
    assert set(table["verdict"]) == {"bracketed"}
    stats = res["summary"]["campaign"]["controllers"][0]
    assert stats["direction"] == "smallest_needed" and stats["bracketed"] == 3
    for i in range(3):
        scenario = pmabc.scenario("S1")
        scenario["duration"] = 1.0
        scenario["events"]["payload"] = []
        scenario["disturbances"]["recoil"][0]["severity"] = float(
            table["disturbances.recoil[0].severity"][i]
        )
        flight = pmabc.simulate(scenario, log_every=1)
        peak = max(float(np.max(np.abs(flight[c]))) for c in ("dphi", "dtheta", "dpsi"))
        assert table["failed"][i] < peak <= table["survived"][i], (i, peak)
    # Every flight of the campaign, with its run.
    assert set(res["run"]) == {0, 1, 2}
    assert len(res["run"]) == int(table["evaluations"].sum())


def test_a_campaign_on_a_local_two_cpu_ray_equals_the_local_campaign(tmp_path: Path) -> None:
    pytest.importorskip("ray")
    import pmabc.ray

    campaign = {
        **MARGIN,
        "tol": 0.5,
        "controllers": ["corrected", "pid"],
        "runs": 3,
        "seed": 2,
        "param": [
            {
                "key": "disturbances.recoil[0].severity",
                "dist": {"kind": "uniform", "lo": 0.2, "hi": 1.5},
            }
        ],
    }
    local = pmabc.margin(campaign, out=tmp_path / "local", jobs=2)
    dist = pmabc.ray.margin(campaign, chunk=2, out=tmp_path / "ray", num_cpus=2)
    for f in ("margin.csv", "margins.csv"):
        assert (tmp_path / "ray" / f).read_bytes() == (tmp_path / "local" / f).read_bytes(), f
    s_local, s_ray = dict(local["summary"]), dict(dist["summary"])
    s_local.pop("wall_s")
    s_ray.pop("wall_s")
    assert s_ray == s_local
    assert len(dist["margins"]["run"]) == 6
    with pytest.raises(pmabc.ScenarioError, match=r"runs = 0 is one search"):
        pmabc.ray.margin(MARGIN, out=tmp_path / "none")


def test_a_resumed_campaign_keeps_its_record_and_writes_the_same_files(tmp_path: Path) -> None:
    campaign = {**MARGIN, "tol": 0.5, "runs": 2, "seed": 1}
    first = pmabc.margin(campaign, out=tmp_path, jobs=1)
    record = (tmp_path / "campaign.jsonl").read_text().splitlines()
    assert len(record) == 3  # a fingerprint line and one line per run
    # Drop run 1 from the record, as a kill before its chunk was synced would.
    (tmp_path / "campaign.jsonl").write_text(record[0] + "\n" + record[1] + "\n")
    again = pmabc.margin(campaign, out=tmp_path, jobs=2, resume=True)
    assert (tmp_path / "campaign.jsonl").read_text().splitlines() == record
    for key in ("survived", "failed"):
        assert np.array_equal(again["margins"][key], first["margins"][key])
