"""Figures of "Hardening": how long and how much memory each refusal of the corpus takes.

Run by hand: ``.venv/bin/python benchmarks/hostile.py`` (about a minute on 2 cores). Each case of
``tests/hostile/*.yaml`` runs as its own ``bubble-render`` process, set up as the test does (in
an empty folder), and its wall time and peak resident memory (the child's ``ru_maxrss``) are
printed, with the worst of each over the corpus against the target: every refusal under 2 s and
200 MB. A process's start (Python, numpy, pydantic) is part of what a user waits for, so it is
included.

Then the loader's own refusals of ``tests/test_scene_limits.py``, in this process (the best of
five): an alias bomb, nesting 100 000 brackets and 2000 keys deep, a FIFO with no writer and a
PNG header claiming 20 000 x 20 000 pixels, each against its target (0.5 s, 1 s for the
nesting). The tests check that each is refused where it starts; these are the times.
"""

from __future__ import annotations

import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from ruamel.yaml import YAML

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tests"))

from test_hostile import CASES, _make  # noqa: E402  (the corpus's own set-up)
from test_scene_limits import ONE, _laughs, _png_header  # noqa: E402

from bubble_render.errors import SceneError  # noqa: E402
from bubble_render.preflight import check_machine  # noqa: E402
from bubble_render.scene_file import load_scene, parse_scene  # noqa: E402


def _address_space_cap() -> None:
    """4 GB of address space a case: a refusal that does not happen fails, not the machine."""
    resource.setrlimit(resource.RLIMIT_AS, (4 << 30, 4 << 30))


def _measure(case_file: Path) -> tuple[float, float, int]:
    """Seconds, peak MB and exit code of one case, run in a fresh folder."""
    case = YAML(typ="safe").load(case_file.read_text(encoding="utf-8"))
    with tempfile.TemporaryDirectory() as folder:
        work = Path(folder) / "work"
        work.mkdir()
        (Path(folder) / "victim.txt").write_text("must survive\n")
        if "scene" in case:
            (work / "scene.yaml").write_text(case["scene"], encoding="utf-8")
        for name, spec in (case.get("files") or {}).items():
            _make(work / name, spec)
        command = [
            sys.executable,
            "-m",
            "bubble_render.cli",
            *map(str, case.get("args", ["scene.yaml"])),
        ]
        start = time.perf_counter()
        process = subprocess.Popen(
            command,
            cwd=work,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
            preexec_fn=_address_space_cap,
        )
        _, status, usage = os.wait4(process.pid, 0)
        seconds = time.perf_counter() - start
    return seconds, usage.ru_maxrss / 1024, os.waitstatus_to_exitcode(status)


def _refusal_seconds(refuse) -> float:
    """The best of five wall times of `refuse()`, which must raise `SceneError`."""
    times = []
    for _ in range(5):
        start = time.perf_counter()
        try:
            refuse()
        except SceneError:
            times.append(time.perf_counter() - start)
        else:
            raise AssertionError("the input was not refused")
    return min(times)


def _loader_refusals() -> None:
    print("the loader's refusals, in process (best of 5)")
    with tempfile.TemporaryDirectory() as folder:
        fifo = Path(folder) / "scene.fifo"
        os.mkfifo(fifo)
        plate = Path(folder) / "plate.png"
        _png_header(plate, 20_000, 20_000)
        scene = Path(folder) / "scene.yaml"
        scene.write_text(ONE + f"render:\n  background: {plate.name}\n")
        cases = [
            ("alias bomb, 9 levels", lambda: parse_scene(ONE + _laughs(9)), 0.5),
            ("flow nesting, 100 000", lambda: parse_scene(ONE + "x: " + "[" * 100_000), 1.0),
            (
                "block nesting, 2000",
                lambda: parse_scene(ONE + "".join(f"{' ' * n}k{n}:\n" for n in range(2000))),
                1.0,
            ),
            ("FIFO with no writer", lambda: load_scene(fifo), 0.5),
            ("PNG header of 20 000^2", lambda: check_machine(load_scene(scene)), 0.5),
        ]
        for name, refuse, target in cases:
            seconds = _refusal_seconds(refuse)
            print(f"   {name:40s} {seconds:8.3f} s (target under {target} s)")


#: scenes whose sources release more than they can place: a box burst of a million bubbles
#: and a point source of 50 000 a second (realistic mode), whose first frame must be refused or
#: simulated in time (target: refused under 2 s or simulated under 60 s)
FLOODS = {
    "box burst of 1 000 000": (
        "  sources: [{name: flood, shape: box, center: [0, -2], size: [8, 1], burst: 1000000, "
        "radius: {distribution: uniform, range: [0.01, 0.02]}}]\n"
        "simulation: {bottom: -3, surface: 3, contour_points: 16}\n"
    ),
    "box burst of 32 000": (
        "  sources: [{name: flood, shape: box, center: [0, -2], size: [8, 1], burst: 32000, "
        "radius: {distribution: uniform, range: [0.01, 0.02]}}]\n"
        "simulation: {bottom: -3, surface: 3, contour_points: 16}\n"
    ),
    "point source at 50 000 a second": (
        "  sources: [{name: jet, shape: point, center: [0, -0.1], rate: 50000, "
        "radius: {distribution: uniform, range: [0.001, 0.002]}}]\n"
        "simulation: {mode: realistic, bottom: -0.2, surface: 0.2}\n"
    ),
}


def _floods() -> None:
    print("sources that release more than they can place: frame 1 of 48, its own process")
    for name, lines in FLOODS.items():
        with tempfile.TemporaryDirectory() as folder:
            scene = Path(folder) / "scene.yaml"
            scene.write_text(
                "version: 1\nframes: {count: 48}\nbubbles:\n"
                + lines
                + "mesh: {level_of_detail: true}\nrender: {camera: {position: [0, 0, 12]}}\n"
                + f"output: {{directory: {folder}/out}}\n"
            )
            start = time.perf_counter()
            done = subprocess.run(
                [
                    sys.executable,
                    "-m",
                    "bubble_render.cli",
                    str(scene),
                    "--stage",
                    "sim",
                    "--frames",
                    "1",
                ],
                capture_output=True,
                text=True,
                timeout=600,
            )
            seconds = time.perf_counter() - start
            what = "simulated" if done.returncode == 0 else f"refused (exit {done.returncode})"
            print(f"   {name:40s} {what:18s} {seconds:8.2f} s")


def main() -> None:
    print(f"{len(CASES)} cases")
    print(f"   {'case':40s} {'exit':>4s} {'seconds':>8s} {'MB':>7s}")
    worst_seconds = worst_memory = (0.0, "")
    for case_file in CASES:
        seconds, megabytes, code = _measure(case_file)
        print(f"   {case_file.stem:40s} {code:4d} {seconds:8.2f} {megabytes:7.0f}")
        worst_seconds = max(worst_seconds, (seconds, case_file.stem))
        worst_memory = max(worst_memory, (megabytes, case_file.stem))
    print(f"worst time   {worst_seconds[0]:.2f} s ({worst_seconds[1]}); target under 2 s")
    print(f"worst memory {worst_memory[0]:.0f} MB ({worst_memory[1]}); target under 200 MB")
    _loader_refusals()
    _floods()


if __name__ == "__main__":
    main()
