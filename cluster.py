"""A sequence's frames on a Dask cluster: ``--workers N`` (a `LocalCluster` of N processes on
this machine) or ``--scheduler ADDRESS`` (an existing cluster, by its address or its scheduler
file, whose workers see the same output folder and scene file).

The simulation stays here (frame N needs frame N-1): the run is simulated once, its simulation
files written as an ``all`` run writes them (a ``render`` run has read them), then the frames
go to the workers in chunks, each a task that renders its part of the run (`Prepared.chunk`:
checked once here, its frames' states at hand, the same numbers the simulation files hold bit
for bit) as a farm's chunk job renders from those files, its frames committed one by one to the
output folder's manifest (`manifest`), so that they are byte-identical to a one-process run's.
A worker keeps its Mitsuba scene from chunk to chunk (`render_loop`), so a scene serves all the
frames a worker renders. A worker that dies has its chunk run again on another: the frames it
had committed are skipped there, so nothing renders twice and nothing is lost. Each frame done
is reported to this process as a Dask event, so progress reads as a one-process run's.
"""

from __future__ import annotations

import contextlib
import json
import logging
import math
import os
import queue
import time
import uuid
from collections.abc import Generator
from concurrent.futures import CancelledError
from dataclasses import replace
from pathlib import Path

from distributed import Client, LocalCluster, get_worker, wait
from distributed.comm import parse_address, parse_host_port
from distributed.diagnostics.plugin import WorkerPlugin

from bubble_render import stopping
from bubble_render.errors import RenderError, SceneError, one_line, shortened
from bubble_render.files import read_bounded, remove_stale
from bubble_render.pipeline import Prepared
from bubble_render.stages import FrameDone

__all__ = ["CHUNKS_PER_WORKER", "RETRIES", "cluster_frames"]

#: chunks a worker gets on average: small enough to balance the load and to lose little with a
#: worker, large enough that the scheduling costs nothing next to a frame
CHUNKS_PER_WORKER = 4
#: how often a chunk that raised is tried again (a worker's death is retried by Dask itself)
RETRIES = 2
#: the most a scheduler file may hold (Dask writes some hundreds of bytes)
MAX_SCHEDULER_FILE_BYTES = 64 << 10
#: seconds between looks at the chunks while no frame is reported
_POLL = 0.2
#: seconds a run waits with no worker on the scheduler before it gives up
NO_WORKER_SECONDS = 120.0


def cluster_frames(
    prepared: Prepared,
    variant: str,
    overwrite: bool = False,
    *,
    workers: int | None = None,
    scheduler: str | None = None,
) -> Generator[FrameDone]:
    """The frames of `prepared` (an ``all`` or ``render`` run), rendered on a Dask cluster,
    each yielded as it is committed (its ``seconds`` the worker's).

    Parameters
    ----------
    workers : int, optional
        Start a `LocalCluster` of this many single-threaded worker processes.
    scheduler : str, optional
        Or use a running cluster: ``tcp://HOST:PORT``, or the path of its scheduler file.

    Raises
    ------
    SceneError
        A stage other than ``all`` and ``render``, or ``output.usd`` (its stage holds every
        frame, so one process writes it).
    RenderError
        When a chunk fails after its retries, or a frame is not whole at the end.

    The run is checked when this is called, before anything starts; the frames come as the
    iterator is read.
    """
    scene = prepared.scene
    if not prepared.stage.renders:
        raise SceneError(
            f"--workers and --scheduler render frames: not --stage {prepared.stage.name}",
            source="command line",
        )
    if scene.output.usd:
        raise SceneError(
            "output.usd writes one stage of every frame from one process: render without "
            "--workers or --scheduler, or set output.usd to false",
            source="command line",
            key="output.usd",
        )
    if (workers is None) == (scheduler is None):
        raise ValueError("give workers or a scheduler, one of the two")
    # a scheduler that is none is refused before the run is announced; one that does not
    # answer, as the run starts, before anything is simulated or written
    address = scheduler_address(scheduler) if scheduler is not None else None
    return _cluster_frames(_travelling(prepared), variant, overwrite, workers, address)


def _travelling(prepared: Prepared) -> Prepared:
    """`prepared` with its scene's paths absolute: a worker started in another folder finds the
    output folder and the scene's inputs (relative to the scene file's folder) as this process
    does."""
    scene = prepared.scene
    output = scene.output.model_copy(update={"directory": os.path.abspath(scene.output.directory)})
    update: dict = {"output": output}
    if scene.source is not None:
        update["source"] = Path(os.path.abspath(scene.source))
    return replace(prepared, scene=scene.model_copy(update=update))


def _cluster_frames(prepared, variant, overwrite, workers, address) -> Generator[FrameDone]:
    with _dask_quiet():
        yield from _cluster_run(prepared, variant, overwrite, workers, address)


@contextlib.contextmanager
def _dask_quiet() -> Generator[None]:
    """Dask's own logging held back to its critical messages while a run uses it: what goes
    wrong (a lost scheduler, no worker) is the run's one line, not Dask's tracebacks."""
    # Dask's logging configuration gives some of its loggers levels of their own
    names = ["distributed"] + [
        name for name in logging.root.manager.loggerDict if name.startswith("distributed.")
    ]
    loggers = [logging.getLogger(name) for name in names]
    levels = [logger.level for logger in loggers]
    for logger in loggers:
        logger.setLevel(logging.CRITICAL)
    try:
        yield
    finally:
        for logger, level in zip(loggers, levels, strict=True):
            logger.setLevel(level)


def _cluster_run(prepared, variant, overwrite, workers, address) -> Generator[FrameDone]:
    scene = prepared.scene
    threads = cluster = None
    if address is not None:
        client = _connect(address)
    else:
        cluster = LocalCluster(
            n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None
        )
        client = Client(cluster)
        threads = max(1, (os.cpu_count() or 1) // workers)  # the machine's cores, shared
    try:
        # simulated once here (its files written as an `all` run writes them), in chunks there
        run = prepared.simulated()
        yield from _frames_on(client, run, variant, overwrite, threads)
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
        remove_stale(scene.output.directory)  # what a killed worker of this host left


class _Mesher(WorkerPlugin):
    """A worker plugin that imports the mesher (pymeshlab) in the worker's main thread when
    the worker starts: imported first in a task's thread, pymeshlab corrupts the heap at exit."""

    name = "bubble-render-mesher"

    def setup(self, worker) -> None:
        import bubble_render.sim.mesh  # noqa: F401


def _connect(address: str) -> Client:
    """A client of the scheduler at `address` (`scheduler_address`); a `SceneError` naming
    ``--scheduler`` when it cannot be reached."""
    try:
        return Client(address, timeout="20s")
    except (OSError, TimeoutError, ValueError, TypeError) as error:
        message = f"cannot reach the Dask scheduler {shortened(address, 80)!r}: {error}"
        raise _refusal(message) from None


def scheduler_address(scheduler: str) -> str:
    """The scheduler's address that `scheduler` gives: itself (``tcp://HOST:PORT``, or
    ``HOST:PORT``), or the ``address`` of the scheduler file at that path, a JSON file of at
    most `MAX_SCHEDULER_FILE_BYTES`; a `SceneError` when it is neither."""
    address = scheduler
    if os.path.lexists(scheduler):
        text = read_bounded(Path(scheduler), MAX_SCHEDULER_FILE_BYTES)
        try:
            document = json.loads(text) if text is not None else None
        except (ValueError, RecursionError):
            document = None
        written = document.get("address") if isinstance(document, dict) else None
        if not isinstance(written, str):
            raise _refusal(
                f"{shortened(scheduler, 80)!r} is not a Dask scheduler file (a JSON file of at "
                f"most {MAX_SCHEDULER_FILE_BYTES >> 10} KB with its address)"
            )
        address = written
    try:
        scheme, location = parse_address(address)
        port = parse_host_port(location)[1] if scheme in ("tcp", "tls") else 1
    except (ValueError, TypeError):
        port = 0
    if not address.strip() or not 0 < int(port) < 65536:
        raise _refusal(
            f"{shortened(address, 80)!r} is not a Dask scheduler's address (tcp://HOST:PORT, a "
            "port of 1 to 65535) or a scheduler file"
        )
    return address


def _refusal(message: str) -> SceneError:
    return SceneError(message, source="command line", key="--scheduler")


def _frames_on(client, run: Prepared, variant, overwrite, threads) -> Generator[FrameDone]:
    """Submit the chunks of `run` (a `Prepared.simulated` run), then yield each frame as its
    event arrives, once; `threads`: each worker's render threads (None: drjit's own choice,
    every core of its machine)."""
    frames = run.frames
    topic = f"bubble-render-{uuid.uuid4().hex[:12]}"
    reports: queue.Queue = queue.Queue()
    reported: set[int] = set()
    futures: list = []
    try:
        client.register_plugin(_Mesher())
        client.subscribe_topic(topic, lambda event: reports.put(event[1]))
        slots = max(1, sum(client.nthreads().values()))
        size = max(1, math.ceil(len(frames) / (slots * CHUNKS_PER_WORKER)))
        chunks = [frames[start : start + size] for start in range(0, len(frames), size)]
        futures = [
            client.submit(
                _render_chunk,
                run.chunk(chunk),
                variant,
                overwrite,
                topic,
                threads,
                key=f"{topic}-frames-{chunk[0]}-{chunk[-1]}",
                retries=RETRIES,
            )
            for chunk in chunks
        ]
        yield from _reported(client, futures, reports, reported, frames)
    except (OSError, CancelledError) as error:  # the scheduler's connection lost
        raise RenderError(
            f"lost the Dask scheduler with {len(frames) - len(reported)} frames to render: "
            f"{one_line(str(error))[:200]} (the frames done are kept: run again)"
        ) from None
    finally:
        with contextlib.suppress(OSError, CancelledError):
            client.cancel(futures)
        with contextlib.suppress(OSError, CancelledError):
            client.unsubscribe_topic(topic)
    missing = sorted(set(frames) - reported)
    if missing:
        raise RenderError(f"frames {missing[:5]} were not rendered on the cluster")


def _reported(client, futures, reports, reported: set[int], frames) -> Generator[FrameDone]:
    """Each frame of `frames` as its report arrives, once (`reported` holds those yielded);
    a chunk that failed, a scheduler that lost the chunks, or no worker for
    `NO_WORKER_SECONDS`, a `RenderError`."""
    last_worker = time.monotonic()
    while len(reported) < len(frames):
        stopping.check()  # a signal the command line took: stop, the chunks cancelled
        try:
            report = reports.get(timeout=_POLL)
        except queue.Empty:
            failed = [future for future in futures if future.status == "error"]
            if failed:
                raise RenderError(f"frames on the cluster: {failed[0].exception()}") from None
            if any(future.status == "cancelled" for future in futures):
                raise CancelledError("the scheduler cancelled the chunks") from None
            if all(future.done() for future in futures) and reports.empty():
                break
            if client.nthreads():
                last_worker = time.monotonic()
            elif time.monotonic() - last_worker > NO_WORKER_SECONDS:
                raise RenderError(
                    f"no Dask worker has been on the scheduler for {NO_WORKER_SECONDS:.0f} s "
                    f"with {len(frames) - len(reported)} frames to render: start workers and "
                    "run again (the frames done are kept)"
                ) from None
            continue
        if report["frame"] in reported:  # a chunk run again after its worker died
            continue
        reported.add(report["frame"])
        yield FrameDone(
            report["frame"],
            report["seconds"],
            report["bubbles"],
            tuple(Path(path) for path in report["paths"]),
            report["timings"],
            report["skipped"],
        )
    wait(futures)


def _render_chunk(chunk: Prepared, variant, overwrite, topic, threads) -> list[int]:
    """On a worker: render `chunk` (a part of a `Prepared.simulated` run, checked and its
    states at hand) on `threads` threads, reporting each frame on `topic`."""
    from bubble_render.render.variant import choose_variant, set_thread_count

    choose_variant(variant)  # this process' libLLVM, before Mitsuba loads
    if threads is not None:
        set_thread_count(threads)
    worker = get_worker()
    for done in chunk.run(variant, overwrite):
        report = {
            "frame": done.frame,
            "seconds": done.seconds,
            "bubbles": done.bubbles,
            "paths": [str(path) for path in done.paths],
            "timings": done.timings,
            "skipped": done.skipped,
        }
        worker.log_event(topic, report)
    return chunk.frames
