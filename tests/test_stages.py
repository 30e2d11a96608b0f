"""The stages: simulation files that render without re-simulating, and the key-frame drawing."""

import json

import numpy as np
import OpenImageIO as oiio
import pytest

from bubble_render.cli import run
from bubble_render.errors import SceneError
from bubble_render.render.images import read_exr
from bubble_render.scene_file import load_scene
from bubble_render.sim import records, simulate, trajectory


def test_simulation_files_read_back_bit_for_bit(write_scene, tmp_path):
    scene = load_scene(write_scene())
    frames = list(simulate.frames(scene, np.random.default_rng(scene.seed)))
    path = tmp_path / "frame.0003.json"
    motion = trajectory.frame_motion(frames[2][1], frames[1][1], None)
    records.write_frame(path, 3, 2, 2.0, "paper", 3, frames[2][1], motion)
    header, bubbles, read_motion = records.read_frame(path)
    assert header["format"] == "bubble-render-simulation" and header["version"] == 4
    assert read_motion.forward.tobytes() == motion.forward.tobytes()
    assert read_motion.backward.tobytes() == motion.backward.tobytes()
    original = frames[2][1]
    assert bubbles.control_points.tobytes() == original.control_points.tobytes()
    assert bubbles.parents == original.parents and np.array_equal(bubbles.ids, original.ids)
    assert np.array_equal(bubbles.born, original.born)
    entry = json.loads(path.read_text())["bubbles"][0]
    assert set(entry) == {
        "id",
        "parents",
        "center",
        "control_points",
        "area",
        "volume",
        "axis",
        "depth",
        "born",
        "backward",
        "forward",
    }


def test_stage_sim_writes_only_json(write_scene, tmp_path, capsys):
    scene = write_scene()
    assert run([str(scene), "--stage", "sim"]) == 0
    written = sorted(
        p.relative_to(tmp_path / "out").as_posix() for p in (tmp_path / "out").rglob("*")
    )
    assert written == ["sim", "sim/frame.0001.json", "sim/frame.0002.json", "sim/frame.0003.json"]
    assert "FRAME 3 DONE" in capsys.readouterr().out


def test_render_stage_runs_from_the_files_and_matches_a_full_run(
    write_scene, tmp_path, monkeypatch
):
    scene = write_scene()
    flags = ["--resolution", "24x16", "--spp", "2", "--frames", "2-3"]
    assert run([str(scene), *flags]) == 0
    full = read_exr(tmp_path / "out" / "bubbles.0003.exr")[1]
    (tmp_path / "out" / "bubbles.0003.exr").unlink()

    def no_simulation(*_):
        raise AssertionError("the render stage simulated")

    monkeypatch.setattr(simulate, "frames", no_simulation)
    # a change of look (the motion's settings are the files')
    assert run([str(scene), *flags, "--stage", "render", "--set", "render.exposure=1"]) == 0
    again = read_exr(tmp_path / "out" / "bubbles.0003.exr")[1]
    assert np.array_equal(full["A"], again["A"])


def test_render_stage_without_simulation_files_says_what_to_run(write_scene, capsys):
    assert run([str(write_scene()), "--stage", "render"]) == 2  # bad input, found up front
    assert "--stage sim" in capsys.readouterr().err


def test_a_foreign_json_file_is_refused(tmp_path):
    path = tmp_path / "frame.0001.json"
    path.write_text('{"format": "other", "version": 1}')
    with pytest.raises(SceneError, match="not a bubble-render-simulation file"):
        records.read_frame(path)


def test_keyframes_draws_one_png_of_contours(write_scene, tmp_path):
    scene = write_scene(changes={"frames.count": 30})
    assert run([str(scene), "--stage", "keyframes"]) == 0
    image = oiio.ImageBuf(str(tmp_path / "out" / "keyframes.png"))
    pixels = image.get_pixels(oiio.FLOAT)
    assert (image.spec().width, image.spec().height) == (5 * 320, 2 * 320)  # 10 panels
    assert sorted(p.name for p in (tmp_path / "out").iterdir()) == ["keyframes.png"]
    ink = pixels.mean(axis=2) < 0.5
    for row in range(2):
        for column in range(5):
            cell = ink[
                row * 320 + 2 : (row + 1) * 320 - 2, column * 320 + 2 : (column + 1) * 320 - 2
            ]
            assert 0.005 < cell.mean() < 0.2  # each frame's two contours, on white


def test_numerical_failure_names_frame_and_bubble_and_leaves_whole_files(
    write_scene, tmp_path, capsys, monkeypatch
):
    from bubble_render.sim.simulate import Simulator

    original = Simulator.step

    def failing(self, bubbles):
        bubbles = original(self, bubbles)
        if self.steps == 2:
            bubbles.control_points[-1, 5] = np.nan
        return bubbles

    monkeypatch.setattr(Simulator, "step", failing)
    assert run([str(write_scene()), "--stage", "sim"]) == 1
    err = capsys.readouterr().err
    assert "frame 3" in err and "bubble 1" in err
    written = sorted(p.name for p in (tmp_path / "out" / "sim").iterdir())
    assert written == ["frame.0001.json", "frame.0002.json"]


def test_render_stage_renders_a_frame_without_bubbles_as_the_plate(write_scene, tmp_path):
    scene = write_scene(
        """\
        version: 1
        frames: {count: 2}
        bubbles: {placed: []}
        render: {resolution: [32, 20], spp: 2}
        output: {directory: OUT, formats: [exr], meshes: false}
        """
    )
    assert run([str(scene), "--stage", "sim"]) == 0
    assert run([str(scene), "--stage", "render"]) == 0
    channels = read_exr(tmp_path / "out" / "bubbles.0002.exr")[1]
    assert not any(
        channels[c].any() for c in "RGBA"
    )  # the element is empty: over the plate, the plate


def test_a_failure_only_in_the_frame_after_the_last_asked_for_fails_nothing(
    write_scene, tmp_path, monkeypatch
):
    from bubble_render.sim.simulate import Simulator

    original = Simulator.step

    def failing(self, bubbles):
        bubbles = original(self, bubbles)
        if self.steps == 2:  # frame 3: only the motion of frame 2 needs it
            bubbles.control_points[-1, 5] = np.nan
        return bubbles

    monkeypatch.setattr(Simulator, "step", failing)
    assert run([str(write_scene()), "--stage", "sim", "--frames", "1-2"]) == 0
    _, _, motion = records.read_frame(tmp_path / "out" / "sim" / "frame.0002.json")
    np.testing.assert_array_equal(motion.forward, motion.backward)


def test_simulation_files_outlive_a_change_of_look_but_not_of_motion(write_scene, capsys):
    scene = write_scene()
    assert run([str(scene), "--stage", "sim"]) == 0
    relit = {"render.spp": 2, "render.exposure": 1}
    assert run([str(write_scene(changes=relit)), "--stage", "render", "--frames", "2"]) == 0
    moved = write_scene(changes={**relit, "seed": 6})
    capsys.readouterr()
    assert run([str(moved), "--stage", "render", "--frames", "2"]) == 2
    assert "simulated with other settings" in capsys.readouterr().err


def test_a_stage_that_would_write_nothing_or_half_a_run_is_refused():
    from bubble_render.stages import STAGES, Stage

    with pytest.raises(ValueError, match="writes nothing"):
        Stage("idle")
    with pytest.raises(ValueError, match="run_files and writes_run go together"):
        Stage("sheet", run_files=("sheet.png",))
    # unasked, the key-frame drawing takes ten frames spread over the 48, the others all 48
    scene = load_scene("scenes/default.yaml")
    keyframes = STAGES["keyframes"].default_frames(scene)
    assert len(keyframes) == 10 and keyframes[0] == 1 and keyframes[-1] == 48
    assert all(STAGES[name].default_frames(scene) == list(range(1, 49)) for name in ("all", "sim"))
