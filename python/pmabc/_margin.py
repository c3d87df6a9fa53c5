"""Failure margins (``pmabc_sim::margin``) from Python: :func:`margin`."""

from __future__ import annotations

import os
import tempfile
from typing import Any, Dict, Optional, Union

import numpy as np

from . import _pmabc as _native
from ._sweep import SweepLike, _column, check_jobs, finish, read_cells, sweep_source

MarginResult = Dict[str, Any]
"""The columns of ``margin.csv`` as numpy arrays, one entry per flight in the file's order
(by controller, round and value): ``controller``, ``status`` and ``step_check`` as str
arrays, ``survived`` and ``bounded`` as bool, the others as float64; plus ``"summary"``
(``summary.json`` as a dict: the bracket per controller), ``"dir"`` and, when pandas is
importable, ``"frame"``. A campaign (``runs`` >= 1) adds a first column ``run`` and
``"margins"``: the columns of ``margins.csv``, one entry per run and controller (``run``,
``seed`` as uint64, the sampled keys, ``controller``, ``verdict``, ``survived`` and ``failed``
as float64 with NaN for a side the search did not find, ``rounds``, ``evaluations``,
``non_monotone``, ``step_caused``); ``summary["campaign"]`` has the quantiles."""

_BOOL_COLUMNS = ("survived", "bounded")
_TEXT_COLUMNS = ("controller", "status", "step_check", "verdict")


def _read_margin_csv(path: str) -> Dict[str, np.ndarray]:
    header, rows = read_cells(path)
    cols = list(zip(*rows)) if rows else [()] * len(header)
    out: Dict[str, np.ndarray] = {}
    for name, c in zip(header, cols):
        if name in _BOOL_COLUMNS and "verdict" not in header:
            out[name] = np.array([v == "1" for v in c], dtype=bool)
        elif name in _TEXT_COLUMNS:
            out[name] = np.array(list(c), dtype=str)
        else:
            out[name] = _column(list(c), name)
    return out


def margin(
    margin: SweepLike,
    out: Optional[Union[str, "os.PathLike[str]"]] = None,
    jobs: Optional[int] = None,
    *,
    refine: Optional[int] = None,
    resume: bool = False,
) -> MarginResult:
    """Search where one scenario field changes each controller's flight from survival to
    failure (or back), as ``pmabc margin`` does, and return every flight and the brackets.

    The search flies both ends of ``[lo, hi]``, then ``points`` values (default 3) evenly
    inside the current bracket at once, keeping the bracket around the change of outcome
    nearest the surviving end; the values flown depend only on the file, not on ``jobs``. The GIL is released
    while the flights execute. See docs/scenarios.md, "Failure margins".

    Args:
        margin: a margin file path, its TOML text, or a dict (``base``, ``key``, ``lo``,
            ``hi``, optional ``tol``, ``points``, ``integer``, ``criterion``, ``refine``,
            ``controllers``, ``fixed = [{"key": ..., "value": ...}]``; for a campaign
            ``runs``, ``seed`` and ``param``, as in :func:`pmabc.sweep`).
        out: directory for ``margin.csv`` and ``summary.json``; a new temporary directory
            when omitted (its path is in the result's ``"dir"``).
        jobs: worker threads (default: every core).
        refine: replaces the file's ``refine`` (0..=4).
        resume: a campaign continues from the runs ``out/campaign.jsonl`` holds (an
            interrupted campaign keeps every finished chunk of runs), as ``--resume``.

    Returns:
        See :data:`MarginResult`; ``result["summary"]["controllers"][i]["survived"]`` and
        ``["failed"]`` are the two sides of controller i's bracket.

    Raises:
        ScenarioError: the file or its base scenario was rejected (nothing is written).
    """
    check_jobs(jobs)
    text, origin = sweep_source(margin, "margin")
    _native.margin_load(text, origin, refine)  # reject a bad file before creating any directory
    out_dir = os.fspath(out) if out is not None else tempfile.mkdtemp(prefix="pmabc-margin-")
    _native.margin_run(text, origin, out_dir, jobs, refine, resume)
    result = finish(_read_margin_csv(os.path.join(out_dir, "margin.csv")), out_dir)
    table = os.path.join(out_dir, "margins.csv")
    if "campaign" in result["summary"] and os.path.exists(table):
        result["margins"] = _read_margin_csv(table)
    return result
