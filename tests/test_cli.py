"""The command line through its public face: exit codes, messages, progress lines, outputs."""

import pytest

from bubble_render.cli import build_parser, run


def test_renders_the_requested_frames(write_scene, tmp_path, capsys):
    scene = write_scene()
    assert run([str(scene), "--frames", "2-3", "--spp", "2", "--resolution", "32x20"]) == 0
    out = capsys.readouterr().out
    assert "FRAME 2 DONE" in out and "FRAME 3 DONE" in out and "FRAME 1 " not in out
    written = sorted(p.name for p in (tmp_path / "out").iterdir())
    assert written == [
        "bubbles.0002.exr",
        "bubbles.0002.png",
        "bubbles.0003.exr",
        "bubbles.0003.png",
        "manifest.json",
        "manifest.json.lock",
        "meshes",
        "sim",
    ]


def test_out_and_seed_flags_override_the_scene(write_scene, tmp_path):
    scene = write_scene()
    target = tmp_path / "elsewhere"
    assert (
        run(
            [
                str(scene),
                "--frames",
                "1",
                "--out",
                str(target),
                "--seed",
                "9",
                "--resolution",
                "16x16",
            ]
        )
        == 0
    )
    assert (target / "bubbles.0001.png").is_file()
    assert (target / "meshes" / "frame.0001.ply").is_file()


@pytest.mark.parametrize(
    ("addition", "expected"),
    [
        ("sed: 1\n", "1: sed: unknown key"),
        ("simulation: {eta: -1}\n", "19: simulation.eta: Input should be greater than 0"),
        ("mesh: {segments: 2.5}\n", "18: mesh.segments: Input should be a valid integer"),
    ],
)
def test_bad_scene_exits_2_with_one_line_and_writes_nothing(
    write_scene, tmp_path, capsys, addition, expected
):
    from conftest import TINY_SCENE

    scene = write_scene(TINY_SCENE + addition)
    line = TINY_SCENE.count("\n") + 1
    assert run([str(scene)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith(f"{scene}:{line}:{expected}") and "\n" not in err
    assert not (tmp_path / "out").exists()


def test_missing_background_exits_2_and_names_the_file(write_scene, tmp_path, capsys):
    scene = write_scene(changes={"render.background": "nowhere/plate.exr"})
    assert run([str(scene)]) == 2
    assert "nowhere/plate.exr" in capsys.readouterr().err
    assert not (tmp_path / "out").exists()


def test_set_overrides_any_key_by_its_dotted_name(write_scene, tmp_path):
    scene = write_scene()
    flags = [
        "--frames",
        "1",
        "--set",
        "output.name=shot_%03d",
        "--set",
        "render.resolution=[16, 12]",
    ]
    assert run([str(scene), *flags]) == 0
    assert (tmp_path / "out" / "shot_001.png").is_file()


@pytest.mark.parametrize(
    "flags",
    [
        ["--set", "simulation.etta=1"],
        ["--set", "simulation.eta=-1"],
        ["--set", "eta"],
        ["--frames", "2-9"],
        ["--frames", "x"],
        ["--resolution", "64"],
        ["--spp", "0"],
        ["--variant", "gpu"],
    ],
)
def test_bad_flags_exit_2(write_scene, tmp_path, flags):
    scene = write_scene()
    try:
        code = run([str(scene), *flags])
    except SystemExit as exit_:
        code = exit_.code
    assert code == 2
    assert not (tmp_path / "out").exists()


def test_missing_scene_file_exits_2(tmp_path, capsys):
    assert run([str(tmp_path / "absent.yaml")]) == 2
    assert "cannot read the scene file" in capsys.readouterr().err


def test_help_explains_every_flag():
    text = build_parser().format_help()
    for flag in ("--frames", "--out", "--spp", "--resolution", "--variant", "--seed"):
        assert flag in text
    assert "1-48x2" in text


def test_without_a_usable_llvm_it_falls_back_to_scalar_with_one_line(write_scene, tmp_path):
    import os
    import subprocess
    import sys

    scene = write_scene()
    environment = {**os.environ, "DRJIT_LIBLLVM_PATH": str(tmp_path / "no-libLLVM.so")}
    command = [sys.executable, "-m", "bubble_render.cli", str(scene), "--frames", "1"]
    result = subprocess.run(command, env=environment, capture_output=True, text=True, check=False)
    assert result.returncode == 0, result.stderr
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and "scalar_rgb" in lines[0] and "libllvm19" in lines[0]
    assert "scalar_rgb" in result.stdout and (tmp_path / "out" / "bubbles.0001.exr").is_file()


@pytest.mark.parametrize(
    ("spp", "steps", "unused"), [(32, 1, True), (64, 1, False), (128, 4, True)]
)
def test_adaptive_sampling_that_cannot_apply_says_so(
    write_scene, capsys, jit_variant, spp, steps, unused
):
    """render.noise needs two rounds of 32 samples a pixel in each sub-frame state: with fewer
    the pixels take a fixed count, and the run says so in one line, naming what it got."""
    changes = {
        "render.variant": jit_variant,
        "render.spp": spp,
        "render.noise": 0.05,
        "render.motion_blur": {"shutter": 0.5 if steps > 1 else 0.0, "steps": steps},
    }
    assert run([str(write_scene(changes=changes)), "--frames", "1"]) == 0
    said = [line for line in capsys.readouterr().err.splitlines() if "render.noise" in line]
    if unused:
        assert len(said) == 1 and "every pixel takes 32" in said[0]
    else:
        assert said == []


def test_a_draft_is_a_quick_look_beside_the_final_frames(write_scene, tmp_path):
    from bubble_render.render.images import read_exr

    scene = write_scene()
    assert run([str(scene), "--frames", "1"]) == 0
    final = (tmp_path / "out" / "bubbles.0001.exr").read_bytes()
    assert run([str(scene), "--frames", "1", "--draft"]) == 0
    spec, _ = read_exr(tmp_path / "out" / "draft" / "bubbles.0001.exr")
    assert (spec.full_width, spec.full_height) == (26, 16)  # 64x40 shrunk, its aspect kept
    assert spec.getattribute("bubble_render:spp") == 4  # the scene's 4, under the draft's 8
    assert (tmp_path / "out" / "bubbles.0001.exr").read_bytes() == final  # the final stays


@pytest.mark.parametrize("level_of_detail", [False, True])
def test_a_crowd_without_level_of_detail_says_what_its_geometry_will_cost(
    write_scene, capsys, level_of_detail
):
    """300 bubbles of the paper's 3240 triangles take Mitsuba over half a second a frame to
    rebuild its ray-tracing structure: without mesh.level_of_detail the run says so in one
    line, naming the key that helps."""
    crowd = {"count": 300, "radius": [0.05, 0.1], "region": [[-3, -2], [3, 2]]}
    changes = {"bubbles.placed": None, "bubbles.random": crowd}
    changes["mesh.level_of_detail"] = level_of_detail
    assert run([str(write_scene(changes=changes)), "--frames", "1"]) == 0
    said = [line for line in capsys.readouterr().err.splitlines() if "ray-tracing" in line]
    if level_of_detail:
        assert said == []
    else:
        assert len(said) == 1 and ": 300 bubbles of 3240 triangles" in said[0]
        assert "mesh.level_of_detail: true" in said[0]


def test_a_frame_is_reported_when_its_files_are_written_not_after_the_next_renders(
    write_scene, tmp_path, monkeypatch
):
    import sys
    import threading

    from bubble_render.render.sequence import SequenceRenderer

    reported = threading.Event()
    waited: list[bool] = []
    render = SequenceRenderer.render

    def second_waits_for_the_first_report(self, *args, **kwargs):
        if waited or reported.is_set():  # frame 2's render ends only once frame 1 is reported
            waited.append(reported.wait(timeout=60))
        else:
            waited.append(True)
        return render(self, *args, **kwargs)

    class Watched:
        """stdout, noting the moment frame 1's line is printed."""

        def __init__(self, stream):
            self.stream = stream

        def write(self, text):
            if text.startswith("FRAME 1 DONE"):
                assert (tmp_path / "out" / "bubbles.0001.png").is_file()
                reported.set()
            return self.stream.write(text)

        def __getattr__(self, name):
            return getattr(self.stream, name)

    monkeypatch.setattr(SequenceRenderer, "render", second_waits_for_the_first_report)
    monkeypatch.setattr(sys, "stdout", Watched(sys.stdout))
    scene = write_scene()
    assert run([str(scene), "--frames", "1-2", "--spp", "2", "--resolution", "32x20"]) == 0
    assert waited == [True, True]
