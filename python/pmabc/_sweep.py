"""Monte Carlo sweeps (``pmabc_sim::sweep``) from Python: :func:`sweep`, and the helpers
:mod:`pmabc.ray` shares (sweep sources, reading ``runs.csv``)."""

from __future__ import annotations

import json
import os
import tempfile
from typing import Any, Dict, List, Mapping, Optional, Tuple, Union

import numpy as np

from . import _dumps
from . import _pmabc as _native
from ._pmabc import ScenarioError

SweepLike = Union[str, "os.PathLike[str]", Mapping[str, Any]]
"""A sweep: a path to a sweep TOML file, TOML text, or a dict (``base``, ``runs``, ``seed``,
``param = [{"key": ..., "dist": {...}}, ...]``)."""

SweepResult = Dict[str, Any]
"""The columns of ``runs.csv`` as numpy arrays (rows sorted by run id; ``run`` and ``seed``
as uint64, exactly; other numeric columns as float64 with NaN for empty cells, text columns such as ``status`` as str arrays), plus
``"summary"`` (``summary.json`` as a dict), ``"dir"`` (where the files are) and, when pandas
is importable, ``"frame"`` (the same table as a ``pandas.DataFrame``)."""


def check_jobs(jobs: Optional[int]) -> None:
    """Refuse ``jobs < 1`` as ``--jobs 0`` is refused (the native pool would quietly use 1)."""
    if jobs is not None and jobs < 1:
        raise ScenarioError(f"jobs = {jobs} is not allowed (must be >= 1, or None for every core)")


def sweep_source(s: SweepLike, kind: str = "sweep") -> Tuple[str, str]:
    """Sweep (or margin search) text and its origin. A relative ``base`` path in it resolves
    against the file's folder, or the working directory for text and dicts."""
    if isinstance(s, Mapping):
        return _native.json_to_toml(_dumps(dict(s))), "<dict>"
    if isinstance(s, os.PathLike) or (isinstance(s, str) and os.path.isfile(s)):
        path = os.fspath(s)
        with open(path, encoding="utf-8") as f:
            return f.read(), path
    if isinstance(s, str) and ("\n" in s or "=" in s):
        return s, "<string>"
    raise ScenarioError(f"{s!r} is neither a {kind} file, {kind} TOML text nor a dict")


#: Integer columns kept exact: a run's seed is a full u64 (float64 holds only 53 bits, so
#: every seed would round), and the run id is an index.
_UINT64_COLUMNS = ("run", "seed")


def _column(cells: List[str], name: str = "") -> np.ndarray:
    if name in _UINT64_COLUMNS:
        try:
            return np.array([int(c) for c in cells], dtype=np.uint64)
        except ValueError:
            pass
    try:
        return np.array([float(c) if c != "" else np.nan for c in cells], dtype=float)
    except ValueError:
        return np.array(cells, dtype=str)


def read_cells(path: str) -> Tuple[List[str], List[List[str]]]:
    """A CSV written by pmabc (no quoting): its header and its rows as cells."""
    with open(path, encoding="utf-8") as f:
        lines = f.read().splitlines()
    return lines[0].split(","), [line.split(",") for line in lines[1:] if line]


def read_runs(path: str) -> Dict[str, np.ndarray]:
    """``runs.csv`` as one numpy array per column, rows sorted by run id."""
    header, rows = read_cells(path)
    rows.sort(key=lambda r: int(r[0]))
    cols = list(zip(*rows)) if rows else [()] * len(header)
    return {name: _column(list(c), name) for name, c in zip(header, cols)}


def finish(out: Dict[str, Any], out_dir: str) -> SweepResult:
    """Add ``summary``, ``dir`` and, with pandas, ``frame`` to the columns of a sweep (or of a
    margin search: :func:`pmabc.margin`)."""
    with open(os.path.join(out_dir, "summary.json"), encoding="utf-8") as f:
        summary = json.load(f)
    columns = dict(out)
    result: SweepResult = dict(columns)
    result["summary"] = summary
    result["dir"] = out_dir
    try:
        import pandas as pd
    except ImportError:
        pass
    else:
        result["frame"] = pd.DataFrame(columns)
    return result


def sweep(
    sweep: SweepLike,
    out: Optional[Union[str, "os.PathLike[str]"]] = None,
    jobs: Optional[int] = None,
    *,
    runs: Optional[int] = None,
    resume: bool = False,
) -> SweepResult:
    """Run a Monte Carlo sweep as ``pmabc sweep`` does and return its table.

    Run ``i`` draws its values from a stream seeded by ``(seed, i)``, so each row depends
    only on the sweep file and ``i``, not on ``jobs`` (see :func:`pmabc.ray.sweep` for the
    same sweep on a Ray cluster). The GIL is released while the runs execute.

    A stopped run's ``step_check`` column says whether flying it at a quarter of the step
    passes the stop (``step_size``: the step, not the controller, stopped it); with
    ``"refine": K`` in the sweep such runs are flown again at dt/4, up to K times, and
    ``refinements`` / ``dt_flown`` say how often and at which step.

    Args:
        sweep: a sweep file path, sweep TOML text, or a dict.
        out: directory for ``runs.csv`` and ``summary.json``; a new temporary directory when
            omitted (its path is in the result's ``"dir"``).
        jobs: worker threads (default: every core).
        runs: overrides the file's number of runs.
        resume: keep the finished runs of an interrupted sweep in ``out`` and run the rest.

    Returns:
        See :data:`SweepResult`.

    Raises:
        ScenarioError: the sweep or its base scenario was rejected.
    """
    check_jobs(jobs)
    text, origin = sweep_source(sweep)
    _native.sweep_load(text, origin)  # reject a bad sweep before creating any directory
    out_dir = os.fspath(out) if out is not None else tempfile.mkdtemp(prefix="pmabc-sweep-")
    _native.sweep_run(text, origin, out_dir, jobs, runs, resume)
    return finish(read_runs(os.path.join(out_dir, "runs.csv")), out_dir)
