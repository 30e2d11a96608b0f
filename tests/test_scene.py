"""The scene format: defaults, the shipped scenes, and errors that point at the file's line."""

import os
import subprocess
import sys
from pathlib import Path

import pytest

from bubble_render.errors import SceneError
from bubble_render.preflight import check_machine
from bubble_render.scene_file import load_scene, parse_scene, with_overrides

ROOT = Path(__file__).resolve().parents[1]

MINIMAL = """\
version: 1
bubbles:
  random: {count: 4, radius: [0.3, 0.7], region: [[-3, -3], [3, -1]]}
"""


def test_minimal_scene_takes_the_documented_defaults():
    scene = parse_scene(MINIMAL)
    assert scene.simulation.contour_points == 90
    assert (scene.mesh.profile_points, scene.mesh.segments) == (45, 36)
    assert scene.render.variant == "auto"
    assert scene.output.name == "bubbles.####"


@pytest.mark.parametrize("path", sorted((ROOT / "scenes").rglob("*.yaml")), ids=lambda p: p.name)
def test_shipped_scenes_are_valid(path):
    assert load_scene(path).version == 1


@pytest.mark.parametrize(
    ("text", "line", "col", "key", "message"),
    [
        (MINIMAL + "sede: 3\n", 4, 1, "sede", "unknown key"),
        (MINIMAL + "frames: {count: many}\n", 4, 17, "frames.count", "valid integer"),
        (MINIMAL + "frames:\n  count: 0\n", 5, 10, "frames.count", "greater than or equal to 1"),
        (
            MINIMAL + "simulation:\n  contour_points: 4\n",
            5,
            19,
            "simulation.contour_points",
            ">= 8",
        ),
        (
            "version: 1\nbubbles:\n  placed:\n    - {center: [0, 0], radius: 1}\n"
            "    - {center: [0, 0], radius: -1}\n",
            5,
            32,
            "bubbles.placed[1].radius",
            "greater than 0",
        ),
        (MINIMAL + "render: {sampler: sobol}\n", 4, 19, "render.sampler", "'independent'"),
        ("version: 2\n" + MINIMAL.split("\n", 1)[1], 1, 10, "version", "1"),
        ("version: 1\n", 1, 1, "bubbles", "Field required"),
    ],
)
def test_errors_name_line_column_and_key(text, line, col, key, message):
    with pytest.raises(SceneError) as caught:
        parse_scene(text, source=Path("scene.yaml"))
    error = caught.value
    assert (error.line, error.col, error.key) == (line, col, key)
    assert message.replace(">= ", "greater than or equal to ") in error.message or message in str(
        error
    )
    assert str(error).startswith(f"scene.yaml:{line}:{col}: {key}: ")


def test_yaml_syntax_errors_have_positions():
    with pytest.raises(SceneError, match=r"^scene.yaml:3:1: not valid YAML"):
        parse_scene("version: 1\nbubbles: [unclosed\n", source=Path("scene.yaml"))


def test_missing_background_is_named(tmp_path):
    scene = tmp_path / "scene.yaml"
    scene.write_text(MINIMAL + "render:\n  background: plates/missing.png\n")
    loaded = load_scene(scene)  # loading reads the scene file alone
    with pytest.raises(SceneError, match=r"scene.yaml:5:15: render.background: .*missing.png"):
        check_machine(loaded)


def test_unreadable_background_is_named(tmp_path):
    (tmp_path / "broken.png").write_bytes(b"not a png at all")
    scene = tmp_path / "scene.yaml"
    scene.write_text(MINIMAL + "render: {background: broken.png}\n")
    with pytest.raises(SceneError, match=r"render.background: image .*broken.png.* not readable"):
        check_machine(load_scene(scene))


def test_overrides_are_validated():
    scene = parse_scene(MINIMAL)
    assert with_overrides(scene, {"render.spp": 8}).render.spp == 8
    with pytest.raises(SceneError, match=r"^overrides: render\.resolution"):
        with_overrides(scene, {"render.resolution": (2, 2)})


@pytest.mark.parametrize(
    ("text", "key", "message"),
    [
        (
            "version: 1\nbubbles:\n  placed:\n    - {center: [0, .nan], radius: 1}\n",
            "bubbles.placed[0].center[1]",
            "finite number",
        ),
        (
            "version: 1\nsimulation: {surface: 2}\n"
            "bubbles:\n  placed:\n    - {center: [0, 5], radius: 1}\n",
            "bubbles.placed[0].center",
            "outside the water",
        ),
        (
            "version: 1\nsimulation: {bottom: -1}\nbubbles:\n"
            "  random: {count: 3, radius: [0.1, 0.2], region: [[-1, -3], [1, 0]]}\n",
            "bubbles.random.region",
            "inside the water",
        ),
        (
            "version: 1\nsimulation: {bottom: 5, surface: 1}\n"
            "bubbles: {placed: [{center: [0, 0], radius: 1}]}\n",
            "simulation",
            "bottom must lie below surface",
        ),
    ],
)
def test_impossible_initial_states_are_refused(text, key, message):
    with pytest.raises(SceneError, match=message) as caught:
        parse_scene(text, source=Path("scene.yaml"))
    assert caught.value.key == key and caught.value.line > 1


@pytest.mark.parametrize("name", ["swap-murky-lake.yaml", "swap-dusk-reef.yaml"])
def test_swap_scenes_simulate_exactly_the_default(name):
    import numpy as np

    from bubble_render.sim import simulate

    def frames(path):
        scene = load_scene(path)
        return [
            b.control_points for _, b in simulate.frames(scene, np.random.default_rng(scene.seed))
        ]

    default, swapped = frames(ROOT / "scenes" / "default.yaml"), frames(ROOT / "scenes" / name)
    assert len(default) == len(swapped)
    assert all(np.array_equal(a, b) for a, b in zip(default, swapped, strict=True))
    assert load_scene(ROOT / "scenes" / name).render.background != "builtin:underwater"


def test_loading_a_scene_reads_the_scene_file_and_nothing_else(tmp_path):
    """load_scene imports no stage and touches no machine state: no renderer (which would
    point drjit at a libLLVM and make its kernel cache), no image decoder; a missing plate is
    the preflight's to refuse."""
    scene = tmp_path / "scene.yaml"
    scene.write_text(MINIMAL + "render:\n  background: plates/missing.png\n")
    code = (
        "import os, sys\n"
        "from bubble_render.scene_file import load_scene\n"
        f"load_scene({str(scene)!r})\n"
        "print(sorted(m for m in sys.modules if m.startswith(('bubble_render.', 'drjit', "
        "'mitsuba', 'OpenImageIO'))))\n"
        "print(os.environ.get('DRJIT_LIBLLVM_PATH'))\n"
    )
    home = tmp_path / "home"
    home.mkdir()
    environment = {**os.environ, "HOME": str(home)}
    environment.pop("DRJIT_LIBLLVM_PATH", None)
    loaded = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, env=environment, check=True
    )
    modules, libllvm = loaded.stdout.splitlines()
    assert modules == str(
        [
            "bubble_render.errors",
            "bubble_render.frames",
            "bubble_render.scene",
            "bubble_render.scene_file",
        ]
    )
    assert libllvm == "None"
    assert not any(home.iterdir())  # no cache folder made


def test_a_refusal_after_overrides_points_at_the_file_unless_the_key_was_overridden(tmp_path):
    scene = tmp_path / "scene.yaml"
    scene.write_text(MINIMAL + "render:\n  background: plates/missing.png\n")
    other_key = with_overrides(load_scene(scene), {"render.spp": 4}, where="command line")
    with pytest.raises(SceneError, match=r"scene.yaml:5:15: render.background: .*missing.png"):
        check_machine(other_key)
    same_key = with_overrides(
        load_scene(scene), {"render.background": "gone.png"}, where="command line"
    )
    with pytest.raises(SceneError, match=r"^command line: render.background: .*gone.png"):
        check_machine(same_key)
