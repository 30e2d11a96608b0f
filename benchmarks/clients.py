"""What real clients say of bubble-render's outputs (issue "Works in the tools it lands in"): a
table of each client, its version, what it says and whether that is what the README promises.

Run by hand from the repository root:
``.venv/bin/python benchmarks/clients.py [--opencue-dtd cjsl-1.15.dtd] [--blender-python
PYTHON]`` (a minute or two on 2 cores). It renders 12 frames of a small realistic scene (two
bubbles that merge, ACEScg EXRs with every pass, a USD stage, PLY meshes) into a temporary
folder and hands them to:

- cryptomatte-api: loads the EXR's Cryptomatte, checks every manifest name's hash against its
  own MurmurHash3, and decodes each bubble's mask; their sum against the EXR's coverage A;
- the OpenEXR bindings: the display and data windows and the channels;
- colour-science: the header's chromaticities against its ACEScg (AP1, ACES white point);
- usd-core's validators (what ``usdchecker`` runs): the stage;
- Blender (bpy), with ``--blender-python`` (a Python 3.11 with ``pip install bpy==5.0.1``, the
  newest wheel for 3.11, in an environment of its own: it wants numpy < 2): imports the stage
  and counts the meshes with points on each frame against the bubbles alive then;
- openjd-cli: ``openjd check`` and ``openjd run`` of ``farm/openjd-job.yaml``;
- lxml with OpenCue's released DTD (``--opencue-dtd``, from OpenCue's
  ``cuebot/src/main/resources/public/dtd/cjsl-1.15.dtd``; not shipped here): validates
  ``farm/opencue-job.xml`` with its placeholders filled;
- a Dask cluster of separate processes (``dask scheduler``, ``dask worker``): renders the
  frames, compared byte for byte with one process's.

A client that is not installed is listed as not run, with how to install it.
"""

from __future__ import annotations

import argparse
import hashlib
import importlib.metadata
import json
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
TOOLS = Path(sys.executable).parent
SCENE = """\
version: 1
seed: 4
frames: {count: 12, fps: 1000}
bubbles:
  placed:
    - {center: [-0.00106, -0.002], radius: 0.0011}
    - {center: [0.00106, -0.002], radius: 0.001}
simulation: {mode: realistic, water: contaminated, contact_time: 0}
render:
  resolution: [160, 90]
  spp: 16
  camera: {fov: 40, position: [0, 0, 0.03], target: [0, 0, 0]}
output:
  directory: out
  formats: [exr, png]
  meshes: true
  usd: true
  colorspace: acescg
"""
#: the run's last frame, in its folder: the one the image clients read
LAST_FRAME = Path("out") / "bubbles.0012.exr"
#: Dask's scheduler and worker, as ``dask scheduler`` and ``dask worker`` run them
SCHEDULER = (sys.executable, "-m", "distributed.cli.dask_scheduler", "--no-dashboard")
WORKER = (sys.executable, "-m", "distributed.cli.dask_worker", "--no-dashboard")
#: a row: the client, its version, what it says, and whether that is as promised (None: not run)
Row = tuple[str, str, str, bool | None]


def _version(distribution: str) -> str:
    try:
        return importlib.metadata.version(distribution)
    except importlib.metadata.PackageNotFoundError:
        return "not installed"


def _checksums(folder: Path) -> dict[str, str]:
    return {
        path.name: hashlib.sha256(path.read_bytes()).hexdigest()
        for path in sorted(folder.glob("bubbles.*"))
        if path.suffix in (".exr", ".png")
    }


def _render(folder: Path, extra: list[str] | None = None) -> subprocess.CompletedProcess:
    return subprocess.run(
        [str(TOOLS / "bubble-render"), str(folder / "scene.yaml"), *(extra or [])],
        capture_output=True,
        text=True,
        cwd=folder,
        check=False,
    )


def cryptomatte(folder: Path) -> Row:
    import cryptomatte_api
    import OpenEXR

    exr = folder / LAST_FRAME
    (matte,) = cryptomatte_api.Cryptomatte.load(str(exr))
    manifest = matte.metadata().manifest()
    stored = dict(manifest.mapping_uint32())
    wrong = [name for name in stored if manifest.hash_uint32(name) != stored[name]]
    masks = matte.masks()
    with OpenEXR.File(str(exr)) as image:
        alpha = image.channels()["RGBA"].pixels[..., 3]
    total = np.sum(list(masks.values()), axis=0)
    miss = float(np.abs(total - alpha).max())
    passed = not wrong and miss < 0.02 and all(mask.sum() > 0 for mask in masks.values())
    said = (
        f"{len(stored)} names, {len(wrong)} hashes wrong; masks sum to the coverage A within "
        f"{miss:.4f}"
    )
    return "cryptomatte-api", _version("cryptomatte-api"), said, passed


def openexr(folder: Path) -> Row:
    import OpenEXR

    with OpenEXR.File(str(folder / LAST_FRAME)) as image:
        header = image.header()
        (x0, y0), (x1, y1) = header["dataWindow"]
        display = header["displayWindow"]
        channels = list(image.channels())  # the names, read while the file is open
    within = 0 <= x0 < x1 <= 159 and 0 <= y0 < y1 <= 89
    display = tuple(tuple(int(value) for value in corner) for corner in display)
    passed = display == ((0, 0), (159, 89)) and within and "RGBA" in channels
    said = (
        f"display window {display}, data window ({x0}, {y0})-({x1}, {y1}), "
        f"{len(channels)} channel groups ({', '.join(channels[:3])}, ...)"
    )
    return "OpenEXR bindings", _version("openexr"), said, passed


def colour_science(folder: Path) -> Row:
    import colour
    import OpenEXR

    with OpenEXR.File(str(folder / LAST_FRAME)) as image:
        written = np.array(image.header()["chromaticities"], dtype=float).reshape(4, 2)
    space = colour.RGB_COLOURSPACES["ACEScg"]
    expected = np.vstack([space.primaries, space.whitepoint])
    miss = float(np.abs(written - expected).max())
    return (
        "colour-science",
        _version("colour-science"),
        f"chromaticities against its ACEScg (AP1, ACES white): largest difference {miss:.1e}",
        miss < 1e-4,
    )


def usd_validators(folder: Path) -> Row:
    from pxr import Usd, UsdValidation

    stage = Usd.Stage.Open(str(folder / "out" / "bubbles.usd"))
    validators = UsdValidation.ValidationRegistry().GetOrLoadAllValidators()
    problems = UsdValidation.ValidationContext(validators).Validate(stage)
    messages = sorted({problem.GetMessage() for problem in problems})
    said = f"{len(validators)} validators, {len(problems)} findings" + (
        f": {messages[0][:80]}" if messages else ""
    )
    return "usd-core validators", _version("usd-core"), said, not problems


def blender(folder: Path, python: Path | None) -> Row:
    if python is None:
        return "Blender (bpy)", "-", "not run: give --blender-python", None
    asked = "import importlib.metadata; print(importlib.metadata.version('bpy'))"
    version = subprocess.run(
        [str(python), "-c", asked], capture_output=True, text=True, check=False
    ).stdout.strip()
    script = f"""
import bpy, json
bpy.ops.wm.read_factory_settings(use_empty=True)
bpy.ops.wm.usd_import(filepath={str(folder / "out" / "bubbles.usd")!r})
shown = {{}}
for frame in (1, 6, 12):
    bpy.context.scene.frame_set(frame)
    graph = bpy.context.evaluated_depsgraph_get()
    shown[frame] = sum(
        1 for o in bpy.context.scene.objects
        if o.type == "MESH" and len(o.evaluated_get(graph).data.vertices) > 0
    )
print("SHOWN", json.dumps(shown))
"""
    done = subprocess.run([str(python), "-c", script], capture_output=True, text=True, check=False)
    lines = [line for line in done.stdout.splitlines() if line.startswith("SHOWN ")]
    if not lines:
        return "Blender (bpy)", version, f"failed: {done.stderr.strip()[-200:]}", False
    shown = {int(k): v for k, v in json.loads(lines[0][6:]).items()}
    alive = _alive(folder)
    said = ", ".join(f"frame {f}: {shown[f]} meshes for {alive[f]} bubbles" for f in shown)
    return "Blender (bpy)", version, said, all(shown[f] == alive[f] for f in shown)


def _alive(folder: Path) -> dict[int, int]:
    """The bubbles alive on frames 1, 6 and 12, from the run's simulation files."""
    from bubble_render.sim import records

    return {
        frame: len(records.read_frame(folder / "out" / "sim" / f"frame.{frame:04d}.json").bubbles)
        for frame in (1, 6, 12)
    }


def openjd(folder: Path) -> Row:
    check = subprocess.run(
        [str(TOOLS / "openjd"), "check", str(ROOT / "farm" / "openjd-job.yaml")],
        capture_output=True,
        text=True,
        check=False,
    )
    out = folder / "openjd"
    command = [str(TOOLS / "openjd"), "run", str(ROOT / "farm" / "openjd-job.yaml")]
    command += ["--step", "Render", "--run-dependencies", "--output", "json"]
    for name, value in {
        "SceneFile": str(folder / "scene.yaml"),
        "OutputDir": str(out),
        "Frames": "1-12:2",
        "FramesPerTask": "4",
        "BubbleRender": str(TOOLS / "bubble-render"),
    }.items():
        command += ["-p", f"{name}={value}"]
    ran = subprocess.run(command, capture_output=True, text=True, check=False)
    report = json.loads(ran.stdout) if ran.returncode == 0 else {}
    frames = sorted(int(path.stem.split(".")[1]) for path in out.glob("bubbles.*.exr"))
    passed = check.returncode == 0 and report.get("status") == "success"
    passed &= frames == list(range(1, 13, 2))
    said = (
        f"check exit {check.returncode}; run {report.get('status', 'failed')}, "
        f"{report.get('chunks_run', 0)} sessions' tasks, frames {frames}"
    )
    return "openjd-cli", _version("openjd-cli"), said, passed


def opencue(folder: Path, dtd: Path | None) -> Row:
    version = _version("lxml")
    if dtd is None:
        return "OpenCue DTD (lxml)", version, "not run: give --opencue-dtd", None
    from lxml import etree

    text = (ROOT / "farm" / "opencue-job.xml").read_text()
    for placeholder, value in {
        "@BUBBLE_RENDER@": str(TOOLS / "bubble-render"),
        "@FRAMES@": "1-12",
        "@SCENE@": str(folder / "scene.yaml"),
        "@OUTPUT@": str(folder / "opencue"),
    }.items():
        text = text.replace(placeholder, value)
    document = etree.fromstring(text.encode())
    definition = etree.DTD(str(dtd))
    valid = definition.validate(document)
    errors = [str(error) for error in definition.error_log.filter_from_errors()]
    said = f"{dtd.name}: {'valid' if valid else 'invalid'}" + (
        f" ({errors[0][:80]})" if errors else ""
    )
    return "OpenCue DTD (lxml)", version, said, valid


def dask_cluster(folder: Path) -> Row:
    import distributed  # noqa: F401  (a missing package is a row of its own, not a wait)

    scheduler_file = folder / "scheduler.json"
    scheduler = subprocess.Popen(
        [*SCHEDULER, "--scheduler-file", str(scheduler_file), "--host", "127.0.0.1"],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    workers = []
    try:
        deadline = time.monotonic() + 60
        while not scheduler_file.exists() and time.monotonic() < deadline:
            time.sleep(0.1)
        if not scheduler_file.exists():
            return "Dask, separate processes", _version("distributed"), "no scheduler", False
        for _ in range(2):
            workers.append(
                subprocess.Popen(
                    [*WORKER, "--scheduler-file", str(scheduler_file), "--nthreads", "1"],
                    stdout=subprocess.DEVNULL,
                    stderr=subprocess.DEVNULL,
                )
            )
        # a USD stage is one process's (the run refuses it with a cluster)
        arguments = ["--scheduler", str(scheduler_file), "--out", str(folder / "dask")]
        done = _render(folder, [*arguments, "--set", "output.usd=false"])
    finally:
        for process in [*workers, scheduler]:
            process.terminate()
        for process in [*workers, scheduler]:
            process.wait(timeout=60)
    alone = _render(folder, ["--out", str(folder / "one"), "--set", "output.usd=false"])
    same = alone.returncode == 0 and _checksums(folder / "dask") == _checksums(folder / "one")
    if done.returncode:
        return "Dask, separate processes", _version("distributed"), done.stderr[-200:], False
    said = (
        f"exit {done.returncode}; {len(_checksums(folder / 'dask'))} files, "
        f"{'identical to' if same else 'not the same as'} one process's"
    )
    return "Dask, separate processes", _version("distributed"), said, same


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--opencue-dtd", type=Path, help="OpenCue's cjsl-1.15.dtd")
    parser.add_argument("--blender-python", type=Path, help="a Python with bpy installed")
    options = parser.parse_args()
    with tempfile.TemporaryDirectory() as name:
        folder = Path(name)
        (folder / "scene.yaml").write_text(SCENE)
        rendered = _render(folder)
        if rendered.returncode:
            raise SystemExit(f"the scene did not render:\n{rendered.stderr}")
        checks: list[Callable[[], Row]] = [
            lambda: cryptomatte(folder),
            lambda: openexr(folder),
            lambda: colour_science(folder),
            lambda: usd_validators(folder),
            lambda: blender(folder, options.blender_python),
            lambda: openjd(folder),
            lambda: opencue(folder, options.opencue_dtd),
            lambda: dask_cluster(folder),
        ]
        print("| client | version | what it says | verdict |")
        print("|---|---|---|---|")
        for check in checks:
            try:
                client, version, said, passed = check()
            except (ImportError, FileNotFoundError) as error:  # a client's package or command
                missing = getattr(error, "name", None) or getattr(error, "filename", None)
                client, version = str(missing), "not installed"
                said, passed = f"not run: install {missing} (see the docstring)", None
            verdict = {True: "pass", False: "FAIL", None: "not run"}[passed]
            print(f"| {client} | {version} | {said} | {verdict} |", flush=True)


if __name__ == "__main__":
    main()
