"""Monte Carlo sweeps on Ray: the same sweep as :func:`pmabc.sweep` (and ``pmabc sweep``),
split into chunks of run ids that run as Ray tasks, merged into one ``runs.csv``.

Every row depends only on the sweep and its run id (run ``i`` is seeded by ``(seed, i)``), so
the merged file, sorted by run id, is identical to the local sweep's for the same seed,
whatever the chunking or the number of workers. Workers rebuild the sweep from its text and
the base scenario's text (shipped with each task), so a base scenario file need not exist on
the workers; they need only ``pmabc`` installed.

Example::

    import pmabc.ray
    res = pmabc.ray.sweep("examples/sweeps/paper.toml", chunk=25)   # local Ray
    res = pmabc.ray.sweep("sweep.toml", address="auto")              # an existing cluster
"""

from __future__ import annotations

import json
import os
import tempfile
import time
from typing import Any, Dict, List, Optional, Sequence, Tuple, Union

from ._sweep import SweepLike, SweepResult, finish, read_runs, sweep_source

__all__ = ["sweep"]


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
    import ray

    from . import _pmabc as _native

    if chunk < 1:
        raise ValueError(f"chunk = {chunk} is not allowed (must be >= 1)")
    text, origin = sweep_source(sweep)
    _name, n_file, header, base = _native.sweep_load(text, origin)
    n = n_file if runs is None else int(runs)
    if n < 1:
        raise ValueError(f"runs = {n} is not allowed (must be >= 1)")
    started = False
    if not ray.is_initialized():
        kw: Dict[str, Any] = {"include_dashboard": False, "log_to_driver": False}
        if address is not None:
            kw["address"] = address
        elif num_cpus is not None:
            kw["num_cpus"] = num_cpus
        ray.init(**kw)
        started = True
    t0 = time.perf_counter()
    try:
        task = ray.remote(_rows)
        ids = list(range(n))
        pending = [
            task.remote(text, origin, base, ids[i : i + chunk]) for i in range(0, n, chunk)
        ]
        rows: Dict[int, str] = {}
        while pending:
            done, pending = ray.wait(pending, num_returns=1)
            for i, row in ray.get(done[0]):
                rows[int(i)] = row
    finally:
        if shutdown or (shutdown is None and started):
            ray.shutdown()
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
