"""Frames on a Dask cluster on loopback: the same bytes as one process, and a worker that dies."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import threading
import time

import pytest
from manifests import BLURRED_SCENE, checksums, whole

from bubble_render.cli import run
from bubble_render.manifest import MANIFEST

pytestmark = pytest.mark.slow

#: long enough that a worker can be killed while frames remain, quick per frame
SCENE = """\
version: 1
seed: 11
frames: {count: 16}
bubbles:
  placed:
    - {center: [-0.7, -0.5], radius: 0.45}
    - {center: [0.6, -0.2], radius: 0.4}
render: {resolution: [48, 32], spp: 8, max_depth: 8, camera: {position: [0, 0, 8]}}
output: {directory: OUT}
"""


def _cluster(workers: int, scheduler_file):
    """A loopback `LocalCluster` of `workers` single-threaded processes whose scheduler writes
    `scheduler_file`, for a run to reach by ``--scheduler``."""
    from distributed import LocalCluster

    return LocalCluster(
        n_workers=workers,
        threads_per_worker=1,
        host="127.0.0.1",
        dashboard_address=None,
        scheduler_kwargs={"scheduler_file": str(scheduler_file)},
    )


def _once_frames_are_done(out, act) -> threading.Thread:
    """A thread, started, that calls `act` once three frames are committed to `out`, and again
    until it says it acted (True), for five minutes at most."""

    def watch() -> None:
        deadline = time.monotonic() + 300
        while time.monotonic() < deadline:
            if (out / MANIFEST).exists() and len(checksums(out)) >= 3 and act():
                return
            time.sleep(0.02)

    thread = threading.Thread(target=watch, daemon=True)
    thread.start()
    return thread


@pytest.fixture
def reference(write_scene, tmp_path) -> dict:
    """The scene's frames rendered by one process: their checksums."""
    assert run([str(write_scene(SCENE)), "--out", str(tmp_path / "one")]) == 0
    return checksums(tmp_path / "one")


def test_workers_render_the_bytes_of_one_process(write_scene, tmp_path, reference):
    scene = write_scene(SCENE)
    done = subprocess.run(
        [sys.executable, "-m", "bubble_render.cli", str(scene), "--workers", "2"],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert done.returncode == 0, done.stderr
    frames = [line.split()[1] for line in done.stdout.splitlines() if line.startswith("FRAME")]
    assert sorted(map(int, frames)) == list(range(1, 17))  # each frame reported once
    assert checksums(tmp_path / "out") == reference
    assert whole(tmp_path / "out")


def test_workers_render_a_blurred_shot_as_one_process_does(write_scene, tmp_path):
    """Each worker's chunk meshes the frames either side of its own, whose shapes their
    shutters reach: the bytes of one process."""
    scene = write_scene(BLURRED_SCENE)
    assert run([str(scene), "--out", str(tmp_path / "one")]) == 0
    assert run([str(scene), "--workers", "2"]) == 0
    assert checksums(tmp_path / "out") == checksums(tmp_path / "one")


def test_a_worker_killed_mid_run_has_its_frames_rendered_elsewhere(
    write_scene, tmp_path, reference, capsys
):
    from distributed import Client

    scene = write_scene(SCENE)
    out = tmp_path / "out"
    scheduler_file = tmp_path / "scheduler.json"
    with (
        _cluster(2, scheduler_file) as cluster,
        Client(cluster) as client,
    ):
        pids = client.run(os.getpid)  # worker address to process id
        killed = []  # (process id, frames whole at the kill)

        def kill_a_busy_worker() -> bool:
            busy = [address for address, keys in client.processing().items() if keys]
            if not busy:  # no worker holds a chunk now
                return False
            # the frames committed so far, and when their files were written
            committed = {
                out / name: (out / name).stat().st_mtime_ns
                for files in checksums(out).values()
                for name in files
            }
            os.kill(pids[busy[0]], signal.SIGKILL)
            killed.append((pids[busy[0]], len(checksums(out)), committed))
            return True

        killer = _once_frames_are_done(out, kill_a_busy_worker)
        assert run([str(scene), "--scheduler", str(scheduler_file)]) == 0
        killer.join(timeout=10)
        assert killed and killed[0][1] < 16  # killed while frames remained
        assert killed[0][0] not in client.run(os.getpid).values()  # the nanny started another
    assert checksums(out) == reference
    assert whole(out)
    # each frame reported done once, and no frame committed before the kill rendered again
    reports = [line.split()[:3] for line in capsys.readouterr().out.splitlines()]
    done = sorted(int(words[1]) for words in reports if words[:1] == ["FRAME"])
    assert done == list(range(1, 17))
    committed = killed[0][2]
    assert {path: path.stat().st_mtime_ns for path in committed} == committed


def test_the_usd_stage_is_refused_on_a_cluster(write_scene, capsys):
    assert run([str(write_scene(SCENE)), "--workers", "2", "--set", "output.usd=true"]) == 2
    assert "output.usd" in capsys.readouterr().err


def test_a_chunk_renders_from_the_prepared_run_without_preparing_or_reading_again(
    write_scene, tmp_path, reference, monkeypatch
):
    """What a worker gets: a part of the run as prepared and simulated once here. It renders
    the bytes of one process with no check, simulation or simulation file of its own."""
    from bubble_render import pipeline
    from bubble_render.scene_file import load_scene
    from bubble_render.sim import records
    from bubble_render.sim import simulate as simulation

    scene = load_scene(write_scene(SCENE))
    run_once = pipeline.prepare(scene, list(range(1, 17)), "all").simulated()
    assert sorted(path.name for path in (tmp_path / "out" / "sim").iterdir())[-1] == (
        "frame.0016.json"
    )  # its simulation files, as an ``all`` run writes them

    def refused(*args, **kwargs):
        raise AssertionError("a chunk prepares, simulates or reads nothing again")

    for module, name in (
        (pipeline, "prepare"),
        (records, "read_frame"),
        (simulation, "frames"),
    ):
        monkeypatch.setattr(module, name, refused)
    for chunk in ([1, 2, 3, 4, 5], [6, 7, 8], [9, 10, 11, 12, 13, 14, 15, 16]):
        done = list(run_once.chunk(chunk).run("llvm_ad_rgb"))
        assert [frame.frame for frame in done] == chunk
    assert checksums(tmp_path / "out") == reference


def test_a_run_with_no_worker_on_the_scheduler_stops_with_one_line(
    write_scene, tmp_path, monkeypatch, capsys
):
    """A scheduler with no worker (all gone): the run gives up after `NO_WORKER_SECONDS` with
    one line, instead of waiting for ever."""
    from bubble_render import cluster

    monkeypatch.setattr(cluster, "NO_WORKER_SECONDS", 1.0)
    scheduler_file = tmp_path / "scheduler.json"
    with _cluster(0, scheduler_file):
        assert run([str(write_scene(SCENE)), "--scheduler", str(scheduler_file)]) == 1
    error = capsys.readouterr().err.strip()
    assert len(error.splitlines()) == 1
    assert error.startswith(
        "error: no Dask worker has been on the scheduler for 1 s with 16 frames"
    )


def test_a_relative_out_reaches_workers_started_in_another_folder(
    write_scene, tmp_path, monkeypatch
):
    """Workers started in one folder, the run in another with a relative ``--out``: the frames
    land where the run meant them, made absolute before they travel."""
    scene = write_scene(SCENE)
    elsewhere, here = tmp_path / "elsewhere", tmp_path / "here"
    elsewhere.mkdir()
    here.mkdir()
    scheduler_file = tmp_path / "scheduler.json"
    monkeypatch.chdir(elsewhere)  # the workers' folder
    with _cluster(1, scheduler_file):
        monkeypatch.chdir(here)
        assert run([str(scene), "--scheduler", str(scheduler_file), "--out", "frames"]) == 0
    assert whole(here / "frames") and len(checksums(here / "frames")) == 16
    assert not (elsewhere / "frames").exists()


def test_a_scheduler_killed_mid_run_is_one_line_and_the_frames_done_are_kept(
    write_scene, tmp_path, capsys
):
    """A separate `dask scheduler` process killed once frames are committed: the run ends with
    one line (not Dask's tracebacks), and a run again keeps the frames it committed."""
    scene = write_scene(SCENE.replace("count: 16", "count: 120"))
    out = tmp_path / "out"
    scheduler_file = tmp_path / "scheduler.json"
    dask = [sys.executable, "-m", "distributed.cli.dask_scheduler"]
    scheduler = subprocess.Popen(
        [*dask, "--scheduler-file", str(scheduler_file), "--no-dashboard", "--host", "127.0.0.1"],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    worker = None
    try:
        deadline = time.monotonic() + 60
        while not scheduler_file.exists() and time.monotonic() < deadline:
            time.sleep(0.1)
        worker = subprocess.Popen(
            [
                sys.executable,
                "-m",
                "distributed.cli.dask_worker",
                "--scheduler-file",
                str(scheduler_file),
                "--nthreads",
                "1",
                "--no-dashboard",
                "--no-nanny",  # one process, which the kill below stops writing
            ],
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
        )

        killer = _once_frames_are_done(out, lambda: scheduler.kill() or True)
        assert run([str(scene), "--scheduler", str(scheduler_file)]) == 1
        killer.join(timeout=10)
    finally:
        scheduler.kill()
        if worker is not None:
            worker.kill()
            worker.wait(timeout=60)  # its writes over: a killed worker may leave a temporary
    error = capsys.readouterr().err.strip()
    assert len(error.splitlines()) == 1 and error.startswith("error: lost the Dask scheduler")
    kept = checksums(out)
    assert 3 <= len(kept) < 120
    # run again, in one process: the frames kept are skipped, the rest rendered
    assert run([str(scene)]) == 0
    assert whole(out) and len(checksums(out)) == 120
    assert all(checksums(out)[frame] == files for frame, files in kept.items())


def test_a_stop_is_honoured_while_the_run_waits_for_a_worker(write_scene, tmp_path, capsys):
    """SIGTERM while a run waits for workers that are not there: it stops at once (exit 143,
    one line), as a one-process run does."""
    scheduler_file = tmp_path / "scheduler.json"
    with _cluster(0, scheduler_file):
        timer = threading.Timer(3.0, os.kill, (os.getpid(), signal.SIGTERM))
        timer.start()
        started = time.monotonic()
        try:
            assert run([str(write_scene(SCENE)), "--scheduler", str(scheduler_file)]) == 143
        finally:
            timer.cancel()
        assert time.monotonic() - started < 30  # the wait for a worker is 120 s
    assert capsys.readouterr().err.strip().startswith("stopped by SIGTERM")
