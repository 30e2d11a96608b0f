"""Faults around a run: links and races at the outputs, signals, broken pipes, odd homes."""

from __future__ import annotations

import errno
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import OpenImageIO as oiio
import pytest

from bubble_render import pipeline
from bubble_render.cli import run
from bubble_render.errors import OutputError, RenderError
from bubble_render.files import atomic_stream, write_bytes
from bubble_render.render import variant as variants
from bubble_render.render.images import read_exr
from bubble_render.scene_file import load_scene

LONG_SCENE = """\
version: 1
frames: {count: 400}
bubbles: {placed: [{center: [0, 0], radius: 0.5}]}
render: {resolution: [24, 16], spp: 1, max_depth: 4, variant: scalar_rgb}
output: {directory: OUT, formats: [exr], meshes: false}
"""


def _leftovers(folder: Path) -> list[Path]:
    return [path for path in folder.rglob("*") if ".partial" in path.name or "probe" in path.name]


def test_a_link_at_the_target_is_replaced_not_followed(tmp_path):
    victim = tmp_path / "victim.txt"
    victim.write_text("must survive")
    target = tmp_path / "out" / "frame.json"
    target.parent.mkdir()
    target.symlink_to(victim)
    write_bytes(target, b"{}")
    assert victim.read_text() == "must survive"
    assert not target.is_symlink() and target.read_bytes() == b"{}"


def test_a_failed_write_leaves_the_old_file_and_no_temporary(tmp_path):
    target = tmp_path / "frame.json"
    target.write_bytes(b"old")
    with pytest.raises(RuntimeError), atomic_stream(target) as stream:
        stream.write(b"half of the new")
        raise RuntimeError("the disk went away")
    assert target.read_bytes() == b"old"
    assert _leftovers(tmp_path) == []


def test_a_full_disk_is_one_line_naming_the_file_and_leaves_no_temporary(tmp_path):
    target = tmp_path / "bubbles.0001.exr"
    with pytest.raises(OutputError) as refusal, atomic_stream(target) as stream:
        stream.write(b"part of a frame")
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
    assert str(refusal.value) == f"cannot write {str(target)!r}: no space left on the device"
    assert not target.exists() and _leftovers(tmp_path) == []


def test_two_writers_of_one_file_never_share_a_temporary(tmp_path):
    target = tmp_path / "frame.json"
    with atomic_stream(target) as first, atomic_stream(target) as second:
        first.write(b"first")
        second.write(b"second")
        assert len(_leftovers(tmp_path)) == 2  # a temporary each
    assert target.read_bytes() == b"first"  # the last to finish wins, whole
    assert _leftovers(tmp_path) == []


def test_an_unwritable_folder_is_refused_before_anything_is_written(write_scene, tmp_path):
    scene = load_scene(write_scene())
    (tmp_path / "out").write_text("a file where the output folder should be")
    with pytest.raises(OutputError, match="cannot write"):
        list(pipeline.run(scene, [1], "sim"))
    assert (tmp_path / "out").read_text().startswith("a file")


def test_a_missing_denoiser_is_found_before_the_simulation_writes(
    write_scene, tmp_path, monkeypatch
):
    import importlib.util

    scene = load_scene(write_scene(changes={"render.denoise": True}))
    real_find_spec = importlib.util.find_spec
    monkeypatch.setattr(
        importlib.util,
        "find_spec",
        lambda name, *rest: None if name == "pyoidn" else real_find_spec(name, *rest),
    )
    with pytest.raises(RenderError, match="pyoidn"):
        list(pipeline.run(scene, [1, 2], "all", "scalar_rgb"))
    assert not any((tmp_path / "out").rglob("*.json"))


def test_a_frame_with_non_finite_pixels_is_an_error_and_is_not_written(
    write_scene, tmp_path, monkeypatch
):
    from bubble_render.render.sequence import SequenceRenderer

    scene = load_scene(write_scene())
    render = SequenceRenderer.render

    def poisoned(self, *args, **kwargs):
        result = render(self, *args, **kwargs)
        result.image[3, 4, 0] = np.nan
        return result

    monkeypatch.setattr(SequenceRenderer, "render", poisoned)
    with pytest.raises(RenderError, match="frame 1 came out with non-finite pixels"):
        list(pipeline.run(scene, [1], "all", "scalar_rgb"))
    assert not list((tmp_path / "out").glob("bubbles.*"))


def test_a_seed_whose_render_seed_passes_2_to_the_31_renders(write_scene, tmp_path):
    scene = write_scene()
    assert run([str(scene), "--frames", "1", "--seed", "2200", "--variant", "scalar_rgb"]) == 0
    header = oiio.ImageInput.open(str(tmp_path / "out" / "bubbles.0001.exr")).spec()
    assert 0 <= header.get_int_attribute("bubble_render:seed") < 2**31


def _cli(scene: Path, *flags: str, **options) -> subprocess.Popen:
    return subprocess.Popen(
        [sys.executable, "-m", "bubble_render.cli", str(scene), *flags],
        stdout=options.pop("stdout", subprocess.PIPE),
        stderr=subprocess.PIPE,
        text=True,
        **options,
    )


@pytest.mark.parametrize(
    ("stop", "code"), [(signal.SIGTERM, 143), (signal.SIGINT, 130), (signal.SIGHUP, 129)]
)
def test_a_signal_stops_the_run_with_whole_frames_and_no_temporaries(
    write_scene, tmp_path, stop, code
):
    process = _cli(write_scene(LONG_SCENE))
    for line in process.stdout:  # wait until frames are being written
        if line.startswith("FRAME 3 DONE"):
            break
    process.send_signal(stop)
    _, errors = process.communicate(timeout=60)
    assert process.returncode == code, errors
    assert errors.strip() == (
        f"stopped by {signal.Signals(stop).name}: the frames written so far are complete"
    )
    out = tmp_path / "out"
    assert _leftovers(out) == []
    frames = sorted(out.glob("bubbles.*.exr"))
    assert 3 <= len(frames) < 400
    for frame in frames:  # every frame on disk is whole
        assert read_exr(frame)[1]["A"].shape == (16, 24)


def test_a_signal_stops_the_simulation_on_the_way_to_a_late_frame(write_scene, tmp_path):
    """Frame 90 000 needs the 89 999 before it simulated first: a SIGTERM then stops the run
    there, nothing written."""
    scene = write_scene(LONG_SCENE, changes={"frames.count": 100_000})
    process = _cli(scene, "--frames", "90000")
    assert process.stdout.readline().startswith("bubble-render ")  # the framing has begun
    time.sleep(1.0)
    process.send_signal(signal.SIGTERM)
    _, errors = process.communicate(timeout=60)  # a watchdog: the unfixed run goes on for long
    assert process.returncode == 143, errors
    assert "stopped by SIGTERM" in errors
    assert not list((tmp_path / "out").glob("bubbles.*"))


def test_the_first_frame_of_a_long_sequence_does_not_wait_for_all_of_it(write_scene, tmp_path):
    """The default camera frames the first `FRAMED_FRAMES` frames, not all 100 000, so
    `--frames 1` renders its frame and stops (the unfixed run frames all of the sequence
    first, for minutes)."""
    from bubble_render.pipeline import FRAMED_FRAMES

    assert FRAMED_FRAMES < 100_000
    scene = write_scene(LONG_SCENE, changes={"frames.count": 100_000})
    process = _cli(scene, "--frames", "1")
    _, errors = process.communicate(timeout=60)  # a watchdog
    assert process.returncode == 0, errors
    assert [path.name for path in (tmp_path / "out").glob("bubbles.*.exr")] == ["bubbles.0001.exr"]


def test_a_reader_that_goes_away_does_not_stop_the_render(write_scene, tmp_path):
    scene = write_scene(LONG_SCENE, changes={"frames.count": 6})
    read, write = os.pipe()
    process = _cli(scene, stdout=write)
    os.close(write)
    os.read(read, 1)  # `| head -c 1`
    os.close(read)
    _, errors = process.communicate(timeout=120)
    assert process.returncode == 0, errors
    assert errors == ""
    assert len(list((tmp_path / "out").glob("bubbles.*.exr"))) == 6


def test_a_closed_stdout_is_no_error(write_scene, tmp_path):
    scene = write_scene(LONG_SCENE, changes={"frames.count": 2})
    command = [sys.executable, "-m", "bubble_render.cli", str(scene)]
    closed = subprocess.run(
        ["bash", "-c", 'exec "$@" >&-', "bash", *command], capture_output=True, text=True
    )
    assert closed.returncode == 0, closed.stderr
    assert closed.stderr == ""
    assert len(list((tmp_path / "out").glob("bubbles.*.exr"))) == 2


def _python(code: str, environment: dict) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, env=environment, timeout=120
    )


def test_with_no_home_the_kernel_cache_goes_to_a_folder_of_the_users(write_scene, tmp_path):
    scene = write_scene()
    environment = {
        key: value for key, value in os.environ.items() if key not in ("HOME", "DRJIT_CACHE_DIR")
    }
    environment["TMPDIR"] = str(tmp_path / "tmp")
    (tmp_path / "tmp").mkdir()
    done = subprocess.run(
        [sys.executable, "-m", "bubble_render.cli", str(scene), "--frames", "1"],
        capture_output=True,
        text=True,
        env=environment,
        timeout=300,
    )
    assert done.returncode == 0, done.stderr
    assert done.stderr == ""  # drjit's "HOME is not set" warning included
    kernels = tmp_path / "tmp" / f"bubble-render-{os.getuid()}" / "kernels"
    assert kernels.is_dir()


def test_an_empty_drjit_cache_dir_is_taken_as_unset(tmp_path):
    """README: kernels never land in ``$HOME/.drjit``; an empty DRJIT_CACHE_DIR (an unset
    shell variable exported) would make drjit put them there."""
    home = tmp_path / "home"
    home.mkdir()
    environment = {**os.environ, "HOME": str(home), "DRJIT_CACHE_DIR": ""}
    environment.pop("XDG_CACHE_HOME", None)
    shown = _python(
        "import os\nfrom bubble_render.render import variant\n"
        "print(os.environ['DRJIT_CACHE_DIR'])\n",
        environment,
    )
    assert shown.returncode == 0, shown.stderr
    assert shown.stdout.strip() == str(home / ".cache" / "bubble-render" / "kernels")


@pytest.mark.parametrize(
    ("environment", "expected"),
    [
        ({"XDG_CACHE_HOME": "/cache", "HOME": "/root"}, "/cache/bubble-render/kernels"),
        ({"HOME": "HOME_FOLDER"}, "HOME_FOLDER/.cache/bubble-render/kernels"),
        ({"HOME": "/nonexistent/nobody"}, "TEMPORARY"),
        ({}, "TEMPORARY"),
    ],
)
def test_the_kernel_cache_folder_follows_the_environment(tmp_path, environment, expected):
    environment = {k: v.replace("HOME_FOLDER", str(tmp_path)) for k, v in environment.items()}
    temporary = f"{os.environ.get('TMPDIR', '/tmp')}/bubble-render-{os.getuid()}/kernels"
    expected = expected.replace("HOME_FOLDER", str(tmp_path)).replace("TEMPORARY", temporary)
    assert str(variants.kernel_cache_dir(environment)) == expected


def test_a_users_libllvm_15_is_replaced_before_drjit_can_load_it(tmp_path):
    old = tmp_path / "libLLVM-15.so.1"
    old.write_bytes(b"")
    environment = {**os.environ, "DRJIT_LIBLLVM_PATH": str(old)}
    shown = _python(
        "import os\n"
        "from bubble_render.render import variant\n"
        "print(os.environ['DRJIT_LIBLLVM_PATH'])\n"
        "print(variant.choose_variant('auto').warning)\n",
        environment,
    )
    assert shown.returncode == 0, shown.stderr  # not 134: libLLVM 15 was never loaded
    path, warning = shown.stdout.splitlines()
    assert path != str(old)
    assert variants.llvm_major(path) is None or variants.llvm_major(path) >= variants.MIN_LLVM
    assert "libLLVM 15" in warning and "warning:" in warning


def test_a_run_that_would_write_over_its_plate_is_refused(write_scene, tmp_path):
    plate = tmp_path / "out" / "bubbles.0001.png"
    plate.parent.mkdir()
    assert oiio.ImageBuf(np.full((8, 8, 3), 0.5, np.float32)).write(str(plate))
    before = plate.read_bytes()
    code = run([str(write_scene(changes={"render.background": str(plate)})), "--frames", "1"])
    assert code == 2
    assert plate.read_bytes() == before


def test_water_too_deep_for_a_framed_camera_is_refused_before_anything_is_written(
    write_scene, tmp_path, capsys
):
    scene = write_scene(
        """\
        version: 1
        frames: {count: 2}
        bubbles: {placed: [{center: [0, 0], radius: 0.5}]}
        render: {resolution: [16, 16], spp: 1, water: {absorption: true, metres_per_unit: 1000}}
        output: {directory: OUT}
        """
    )
    assert run([str(scene)]) == 2
    assert "m of water from the camera" in capsys.readouterr().err
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize(
    ("bubble", "camera"),
    [
        # a bubble at the coordinate limit: the framed camera stands past it, and may
        ("{center: [0, 0], radius: 1.0e+5}", ""),
        # a lens a hundred times wider than the view, focused just in front of it
        (
            "{center: [0, 0], radius: 0.5}",
            "camera: {position: [0, 0, 14], target: [0, 0, 0], aperture: 50.0,"
            " focus_distance: 0.01},",
        ),
    ],
)
def test_settings_at_the_limits_render_finite_frames(write_scene, tmp_path, bubble, camera):
    scene = write_scene(
        f"""\
        version: 1
        frames: {{count: 1}}
        bubbles: {{placed: [{bubble}]}}
        render: {{{camera} resolution: [16, 12], spp: 1}}
        output: {{directory: OUT, formats: [exr], meshes: false}}
        """
    )
    assert run([str(scene), "--variant", "scalar_rgb"]) == 0
    channels = read_exr(tmp_path / "out" / "bubbles.0001.exr")[1]
    assert all(np.isfinite(channel).all() for channel in channels.values())


def test_a_plate_brighter_than_half_floats_hold_writes_no_inf(write_scene, tmp_path):
    plate = tmp_path / "bright.exr"
    assert oiio.ImageBuf(np.full((12, 16, 3), 1e5, np.float32)).write(str(plate))
    scene = write_scene(changes={"render.background": str(plate)})
    assert run([str(scene), "--frames", "1", "--variant", "scalar_rgb"]) == 0
    channels = read_exr(tmp_path / "out" / "bubbles.0001.exr")[1]
    assert all(np.isfinite(channel).all() for channel in channels.values())
    assert (
        max(channels[c].max() for c in "RGB") == 65504.0
    )  # the brightest half, where a bubble shows the plate


@pytest.mark.parametrize("delay", [0.25, 0.5, 1.0])
def test_ctrl_c_while_the_run_starts_up_gives_one_line(write_scene, tmp_path, delay):
    # from the imports of the simulation and of Mitsuba to the first frame
    process = _cli(write_scene(LONG_SCENE, changes={"render.variant": "auto"}))
    time.sleep(delay)
    process.send_signal(signal.SIGINT)
    _, errors = process.communicate(timeout=60)
    if process.returncode == 0:  # it had finished: nothing to stop
        return
    assert process.returncode == 130, errors
    assert errors.strip() == "stopped by SIGINT: the frames written so far are complete"
    out = tmp_path / "out"
    assert not out.exists() or _leftovers(out) == []


def test_a_usd_stage_that_cannot_be_written_is_one_line_and_leaves_no_temporary(tmp_path):
    """A disk that fills while the stage is written: USD raises its own exception, whose text
    is several lines of its call site; the run says it in one, and keeps no half file."""
    from pxr import Tf

    from bubble_render.sim.usd import UsdSequence

    sequence = UsdSequence(24.0, 1.0)

    class FullDisk:
        def Export(self, path):  # USD's name
            Tf.RaiseRuntimeError("No space left on device")

    sequence.stage.GetRootLayer = FullDisk  # type: ignore[method-assign]
    with pytest.raises(OutputError) as refused:
        sequence.save(tmp_path / "bubbles.usd")
    message = str(refused.value)
    assert message.startswith(f"cannot write {str(tmp_path / 'bubbles.usd')!r}: USD says ")
    assert message.endswith("No space left on device") and "\n" not in message
    assert list(tmp_path.iterdir()) == []
