"""Execute a sweep: local (all cores) or on a Dask distributed cluster, with resume.

Local: chunks run one after another in this process, each on all cores (the
batch engine's ``prange`` loop). Dask: each chunk is a task; a worker runs it with the serial kernel (the
cluster's workers and threads give the parallelism) and sends back its rows;
this process writes each chunk as it arrives. Either way the rows of a run are
a function of the spec and the run index only.
"""
import json
import math
import os
import time
from dataclasses import dataclass, field

from .execute import execute_chunk, prepare_chunk, run_chunk_remote
from .store import ChunkStore

DEFAULT_CHUNK = 100


def default_workers():
    """All local cores (as numba counts them)."""
    import numba

    return numba.config.NUMBA_NUM_THREADS


def chunks_of(indices, size):
    """Split sorted run indices into lists of at most ``size``."""
    indices = sorted(indices)
    return [indices[i:i + size] for i in range(0, len(indices), size)]


@dataclass
class SweepOutcome:
    """What a call of :func:`run_sweep` did."""

    results: object  # pandas.DataFrame of all runs
    computed: int  # runs computed by this call
    skipped: int  # runs found already stored
    wall_s: float
    compute_s: float = 0.0
    chunks: int = 0
    counts: dict = field(default_factory=dict)


def _local(plan, chunks, workers):
    # Building a chunk (Python) and running it (compiled, all cores) alternate; running
    # the build in a helper thread meanwhile was measured slower (docs/performance.md).
    for chunk in chunks:
        yield execute_chunk(plan, prepare_chunk(plan, chunk), parallel=True, threads=workers)


def _dask(plan, chunks, scheduler):
    try:
        from distributed import Client, as_completed
    except ImportError:  # pragma: no cover
        raise RuntimeError("--scheduler needs dask.distributed: "
                           "pip install 'railslip[distributed]'") from None
    client = scheduler if hasattr(scheduler, "submit") else Client(scheduler, timeout="10s")
    own = client is not scheduler
    try:
        spec_json = json.dumps(plan.raw, sort_keys=True)
        futures = [client.submit(run_chunk_remote, spec_json, plan.source, c, pure=False,
                                 key=f"railslip-sweep-{plan.fingerprint}-{c[0]}-{time.time_ns()}")
                   for c in chunks]
        try:
            for fut in as_completed(futures):
                yield fut.result()
                fut.release()
        finally:
            for fut in futures:
                fut.cancel()
    finally:
        if own:
            client.close()


def run_sweep(plan, out, workers=None, scheduler=None, chunk_size=None, overwrite=False,
              on_chunk=None, progress=None):
    """Run every missing run of ``plan`` and store the results at ``out``.

    Parameters
    ----------
    plan : SweepPlan
        The validated spec (:func:`railslip.sweep.load_spec`).
    out : str
        Parquet file of the results (``OUT.parts/`` holds chunks while running).
    workers : int, optional
        Local threads (default: all cores). Ignored with ``scheduler``.
    scheduler : str or distributed.Client, optional
        Address ``tcp://HOST:PORT`` of a Dask scheduler, or a client.
    chunk_size : int, optional
        Runs per chunk (default: the spec's ``chunk_size`` or 100).
    overwrite : bool
        Discard results of a different sweep found at ``out``.
    on_chunk : callable, optional
        Called with each stored chunk's DataFrame.
    progress : callable, optional
        ``progress(done_runs, total_runs)`` after each chunk.

    Returns
    -------
    SweepOutcome
    """
    t0 = time.perf_counter()
    store = ChunkStore(out, plan.fingerprint, plan.total,
                       meta={"spec": plan.raw, "source": plan.source}, overwrite=overwrite)
    done = store.done()
    todo = [i for i in range(plan.total) if i not in done]
    size = chunk_size or plan.spec.chunk_size or DEFAULT_CHUNK
    if scheduler is None:
        workers = workers or default_workers()
        if todo:  # a few chunks at least (progress, resume), each >= 4 runs per thread
            size = min(size, max(4 * workers, math.ceil(len(todo) / 4)))
    chunks = chunks_of(todo, size)
    outcome = SweepOutcome(None, 0, len(done), 0.0)
    if progress:
        progress(len(done), plan.total)
    stream = _local(plan, chunks, workers) if scheduler is None else _dask(plan, chunks,
                                                                          scheduler)
    stored = len(done)
    for df in stream:
        store.write(df)
        stored += len(df)
        outcome.computed += len(df)
        outcome.chunks += 1
        outcome.compute_s += df.attrs.get("compute_s", 0.0)
        if on_chunk:
            on_chunk(df)
        if progress:
            progress(stored, plan.total)
    results = store.finalize()
    outcome.results = results
    outcome.counts = results["status"].value_counts().to_dict()
    outcome.wall_s = time.perf_counter() - t0
    return outcome


def write_provenance(plan, out):
    """JSON of the spec next to the results (``OUT.spec.json``)."""
    path = os.path.splitext(str(out))[0] + ".spec.json"
    with open(path, "w") as fh:
        json.dump({"source": plan.source, "fingerprint": plan.fingerprint,
                   "runs": plan.total, "spec": plan.raw}, fh, indent=2, default=str)
    return path
