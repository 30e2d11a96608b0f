"""Figures of resume and the Dask engine, from the command line as a farm runs it.

Run by hand from the repository root: ``.venv/bin/python benchmarks/farm.py [SECTION ...]``
(sections: ``kill``, ``throughput``, ``skip``; all by default; several minutes on 2 cores).

1. kill: a 48-frame low-resolution render (the default scene at 320x180, 128 spp) killed with
   SIGKILL at 20 random moments, resumed each time, then run to the end: every frame against an
   uninterrupted run's (the manifests' SHA-256 and the files on disk), and the temporaries left.
2. throughput: the default scene's 48 frames (640x360, 128 spp) by one process and with
   ``--workers 1`` and ``--workers 2``: frames per minute, and the scheduling overhead per frame
   (``--workers 1`` against one process, the cluster's start-up apart).
3. skip: the cost of a skipped frame, rerunning a finished 48-frame render: in-process (the
   manifest check alone) and as a whole command (Python and the imports included).
"""

from __future__ import annotations

import json
import random
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SCENE = ROOT / "scenes" / "default.yaml"
#: a fixed spp (the default scene samples adaptively)
FIXED = ["--set", "render.noise=null"]
LOW = ["--resolution", "320x180", "--spp", "32", *FIXED]
#: the render killed: low resolution, with samples enough that its frames take a while
KILLED = ["--resolution", "320x180", "--spp", "128", *FIXED]
KILLS = 20


def _command(out: Path, *flags: str) -> list[str]:
    return [sys.executable, "-m", "bubble_render.cli", str(SCENE), "--out", str(out), *flags]


def _timed(out: Path, *flags: str) -> float:
    start = time.perf_counter()
    subprocess.run(_command(out, *flags), check=True, capture_output=True)
    return time.perf_counter() - start


def _checksums(folder: Path) -> dict:
    entries = json.loads((folder / "manifest.json").read_text())["frames"]
    return {frame: entry["files"] for frame, entry in entries.items()}


def kill(folder: Path) -> None:
    from bubble_render.manifest import file_record

    reference, killed = folder / "reference", folder / "killed"
    whole = _timed(reference, *KILLED)
    generator = random.Random(20261215)
    moments = []
    for _ in range(KILLS):
        # a quarter of a whole run: some kills land while it starts, most while frames render,
        # and each resume gets a few frames further, so that all 20 find work to interrupt
        moment = generator.uniform(0.0, whole / 4)
        process = subprocess.Popen(
            _command(killed, *KILLED), stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL
        )
        time.sleep(moment)
        process.send_signal(signal.SIGKILL)
        process.wait()
        done = len(_checksums(killed)) if (killed / "manifest.json").exists() else 0
        moments.append((moment, done))
    subprocess.run(_command(killed, *KILLED), check=True, capture_output=True)
    same = _checksums(killed) == _checksums(reference)
    on_disk = all(
        file_record(killed / name) == record
        for files in _checksums(killed).values()
        for name, record in files.items()
    )
    leftovers = [path for path in killed.rglob("*") if ".partial" in path.name]
    print(f"kill: an uninterrupted run takes {whole:.1f} s; killed at (seconds, frames whole):")
    print("  " + ", ".join(f"{moment:.1f} s/{done}" for moment, done in moments))
    print(
        f"kill: after the last resume {len(_checksums(killed))} frames, identical to the "
        f"uninterrupted run's: {same}; files on disk match the manifest: {on_disk}; "
        f"temporaries left: {len(leftovers)}"
    )


def throughput(folder: Path) -> None:
    from distributed import Client, LocalCluster

    start = time.perf_counter()
    with LocalCluster(n_workers=1, threads_per_worker=1, dashboard_address=None) as cluster:
        Client(cluster).close()
    startup = time.perf_counter() - start
    seconds = {
        "one process": _timed(folder / "one", *FIXED),
        "--workers 1": _timed(folder / "workers1", "--workers", "1", *FIXED),
        "--workers 2": _timed(folder / "workers2", "--workers", "2", *FIXED),
    }
    for name, wall in seconds.items():
        print(f"throughput: {name}: {wall:.1f} s, {48 * 60 / wall:.0f} frames per minute")
    overhead = (seconds["--workers 1"] - startup - seconds["one process"]) / 48
    print(
        f"throughput: a LocalCluster of one worker starts in {startup:.1f} s; scheduling "
        f"overhead {overhead * 1000:.0f} ms per frame"
    )
    same = _checksums(folder / "workers2") == _checksums(folder / "one")
    print(f"throughput: --workers 2 frames identical to one process's: {same}")


def skip(folder: Path) -> None:
    from bubble_render.pipeline import prepare
    from bubble_render.render.variant import choose_variant
    from bubble_render.scene_file import load_scene, with_overrides

    out = folder / "skip"
    subprocess.run(_command(out, *LOW), check=True, capture_output=True)
    overrides = {"output.directory": str(out), "render.resolution": [320, 180], "render.spp": 32}
    overrides["render.noise"] = None
    scene = with_overrides(load_scene(SCENE), overrides)
    frames = list(range(1, 49))
    start = time.perf_counter()
    variant = choose_variant(scene.render.variant).variant
    skipped = sum(done.skipped for done in prepare(scene, frames, "all").run(variant))
    in_process = (time.perf_counter() - start) / 48
    rerun = _timed(out, *LOW)
    print(
        f"skip: {skipped} frames skipped, {in_process * 1000:.1f} ms each in-process; the whole "
        f"rerun takes {rerun:.2f} s ({rerun / 48 * 1000:.0f} ms a frame, start-up included)"
    )


def main() -> None:
    sections = {"kill": kill, "throughput": throughput, "skip": skip}
    chosen = sys.argv[1:] or list(sections)
    with tempfile.TemporaryDirectory() as folder:
        for name in chosen:
            sections[name](Path(folder))


if __name__ == "__main__":
    main()
