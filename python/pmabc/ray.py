"""Monte Carlo sweeps and margin campaigns on Ray: the same sweep as :func:`pmabc.sweep`
(and ``pmabc sweep``), or the same campaign of failure margins as :func:`pmabc.margin` (a
margin file with ``runs`` >= 1), split into chunks of run ids that run as Ray tasks, merged
into one ``runs.csv`` (or ``margin.csv`` and ``margins.csv``).

Every row depends only on the sweep and its run id (run ``i`` is seeded by ``(seed, i)``), so
the merged file, sorted by run id, is identical to the local sweep's for the same seed,
whatever the chunking or the number of workers. Workers rebuild the sweep from its text and
the base scenario's text (shipped with each task), so a base scenario file need not exist on
the workers; they need only ``pmabc`` installed.

Example::

    import pmabc.ray
    res = pmabc.ray.sweep("examples/sweeps/paper.toml", chunk=25)   # local Ray
    res = pmabc.ray.sweep("sweep.toml", address="auto")              # an existing cluster
    res = pmabc.ray.margin("campaign.toml", chunk=4)                 # margins per run
"""

from __future__ import annotations

import json
import os
import tempfile
import time
from typing import Any, Callable, Dict, List, Optional, Sequence, Tuple, Union

from ._sweep import SweepLike, SweepResult, finish, read_runs, sweep_source

__all__ = ["sweep", "margin"]


class _Ray:
    """Ray for one call: initialised here unless it already is (then left as it was), and
    shut down afterwards if ``shutdown`` says so (default: only if it was started here)."""

    def __init__(
        self, address: Optional[str], num_cpus: Optional[int], shutdown: Optional[bool]
    ) -> None:
        import ray

        self.ray = ray
        self.started = False
        self.shutdown = shutdown
        if not ray.is_initialized():
            kw: Dict[str, Any] = {"include_dashboard": False, "log_to_driver": False}
            if address is not None:
                kw["address"] = address
            elif num_cpus is not None:
                kw["num_cpus"] = num_cpus
            ray.init(**kw)
            self.started = True

    def __enter__(self) -> Any:
        return self.ray

    def __exit__(self, *exc: Any) -> None:
        if self.shutdown or (self.shutdown is None and self.started):
            self.ray.shutdown()


def _map_chunks(
    ray: Any, fn: Any, n: int, chunk: int, args: Callable[[List[int]], Tuple[Any, ...]]
) -> List[Any]:
    """Run ``fn(*args(ids))`` as one Ray task per ``chunk`` of the ids 0..n and concatenate
    the tasks' lists of results as they finish (in any order)."""
    task = ray.remote(fn)
    ids = list(range(n))
    pending = [task.remote(*args(ids[i : i + chunk])) for i in range(0, n, chunk)]
    out: List[Any] = []
    while pending:
        done, pending = ray.wait(pending, num_returns=1)
        out.extend(ray.get(done[0]))
    return out


def _check_chunk(chunk: int) -> None:
    if chunk < 1:
        raise ValueError(f"chunk = {chunk} is not allowed (must be >= 1)")


def _rows(text: str, origin: str, base: str, ids: Sequence[int]) -> List[Tuple[int, str]]:
    """One chunk: the ``runs.csv`` rows of ``ids`` (runs inside the Ray worker)."""
    from . import _pmabc as _native

    return list(_native.sweep_rows(text, origin, base, list(ids)))


def sweep(
    sweep: SweepLike,
    address: Optional[str] = None,
    chunk: int = 10,
    *,
    out: Optional[Union[str, "os.PathLike[str]"]] = None,
    runs: Optional[int] = None,
    num_cpus: Optional[int] = None,
    shutdown: Optional[bool] = None,
) -> SweepResult:
    """Run a sweep as Ray tasks of ``chunk`` runs each and merge them into ``runs.csv``.

    Args:
        sweep: a sweep file path, sweep TOML text, or a dict (as for :func:`pmabc.sweep`).
        address: a Ray cluster address (``"auto"``, ``"ray://host:10001"``, …); a local Ray
            is started when omitted and Ray is not initialised yet.
        chunk: run ids per task (≥ 1). Larger chunks amortise task overhead; smaller ones
            balance load.
        out: directory for ``runs.csv`` (rows sorted by run id) and ``summary.json``; a new
            temporary directory when omitted. A sweep the directory held is replaced, as by
            ``pmabc sweep`` without ``--resume``.
        runs: overrides the file's number of runs.
        num_cpus: CPUs of the local Ray started here (ignored with ``address``).
        shutdown: shut Ray down afterwards; default: only if this call started it.

    Returns:
        As :func:`pmabc.sweep`; ``summary["executed"]`` counts the runs done on Ray and
        ``summary["wall_s"]`` is the wall time of the whole distributed sweep.
    """
    from . import _pmabc as _native

    _check_chunk(chunk)
    text, origin = sweep_source(sweep)
    _name, n_file, header, base = _native.sweep_load(text, origin)
    n = n_file if runs is None else int(runs)
    if n < 1:
        raise ValueError(f"runs = {n} is not allowed (must be >= 1)")
    t0 = time.perf_counter()
    with _Ray(address, num_cpus, shutdown) as ray:
        done = _map_chunks(ray, _rows, n, chunk, lambda ids: (text, origin, base, ids))
    rows: Dict[int, str] = {int(i): row for i, row in done}
    wall = time.perf_counter() - t0
    out_dir = os.fspath(out) if out is not None else tempfile.mkdtemp(prefix="pmabc-ray-sweep-")
    os.makedirs(out_dir, exist_ok=True)
    # A new sweep replaces what a directory held, as ``pmabc sweep`` without ``--resume``
    # does: the old sweep's fingerprint, summary and Parquet file go first. (Left in place,
    # the fingerprint would refuse the summary below after the rows had replaced the old
    # runs.csv.)
    for stale in ("sweep.fingerprint", "summary.json", "runs.parquet"):
        try:
            os.remove(os.path.join(out_dir, stale))
        except FileNotFoundError:
            pass
    csv = os.path.join(out_dir, "runs.csv")
    tmp = csv + ".partial"
    with open(tmp, "w", encoding="utf-8") as f:
        f.write(header + "\n")
        for i in sorted(rows):
            f.write(rows[i] + "\n")
    os.replace(tmp, csv)
    # The summary is the local sweep's own (pmabc_sim::sweep): resuming over the complete
    # runs.csv executes nothing and summarises the file. Its run counts and wall time are
    # then those of the distributed sweep.
    _native.sweep_run(text, origin, out_dir, None, n, True)
    spath = os.path.join(out_dir, "summary.json")
    with open(spath, encoding="utf-8") as f:
        summary = json.load(f)
    summary.update({"resumed": 0, "executed": n, "wall_s": wall})
    with open(spath, "w", encoding="utf-8") as f:
        json.dump(summary, f, indent=2)
    return finish(read_runs(csv), out_dir)


def _margin_runs(
    text: str, origin: str, base: str, ids: Sequence[int], refine: Optional[int]
) -> List[Tuple[int, List[str], List[str]]]:
    """One chunk of a margin campaign: each run's rows (runs inside the Ray worker)."""
    from . import _pmabc as _native

    return list(_native.margin_campaign_runs(text, origin, base, list(ids), refine))


def margin(
    margin: SweepLike,
    address: Optional[str] = None,
    chunk: int = 4,
    *,
    out: Optional[Union[str, "os.PathLike[str]"]] = None,
    refine: Optional[int] = None,
    num_cpus: Optional[int] = None,
    shutdown: Optional[bool] = None,
) -> Dict[str, Any]:
    """Run a margin campaign (a margin file with ``runs`` >= 1) as Ray tasks of ``chunk``
    runs each; every run is searched under every controller inside its task. The files are
    those of :func:`pmabc.margin` (and ``pmabc margin``) byte for byte, apart from
    ``summary.json``'s ``wall_s`` (the distributed campaign's).

    Args:
        margin: a margin file path, its TOML text, or a dict (as for :func:`pmabc.margin`).
        address, num_cpus, shutdown: as for :func:`sweep`.
        chunk: run ids per task (>= 1). A run costs ``evaluations`` flights per controller.
        out: directory for ``margin.csv``, ``margins.csv`` and ``summary.json``; a new
            temporary directory when omitted.
        refine: replaces the file's ``refine`` (0..=4).

    Returns:
        As :func:`pmabc.margin` for a campaign.

    Raises:
        ScenarioError: the file was rejected, or it is not a campaign (``runs`` = 0: a single
            search has no runs to distribute; use :func:`pmabc.margin`).
    """
    from . import _pmabc as _native
    from ._margin import _read_margin_csv

    _check_chunk(chunk)
    text, origin = sweep_source(margin, "margin")
    n, base = _native.margin_campaign_load(text, origin, refine)
    if n < 1:
        raise _native.ScenarioError(
            f"{origin}: runs = 0 is one search on the base scenario, with nothing to distribute "
            "(set runs >= 1 for a campaign, or use pmabc.margin)"
        )
    t0 = time.perf_counter()
    with _Ray(address, num_cpus, shutdown) as ray:
        runs = _map_chunks(
            ray, _margin_runs, n, chunk, lambda ids: (text, origin, base, ids, refine)
        )
    wall = time.perf_counter() - t0
    out_dir = os.fspath(out) if out is not None else tempfile.mkdtemp(prefix="pmabc-ray-margin-")
    _native.margin_campaign_write(text, origin, base, out_dir, runs, wall, refine)
    result = finish(_read_margin_csv(os.path.join(out_dir, "margin.csv")), out_dir)
    result["margins"] = _read_margin_csv(os.path.join(out_dir, "margins.csv"))
    return result
