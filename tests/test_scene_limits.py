"""Hostile scene files are refused, quickly, as one `SceneError` naming the place and the rule.

Each class of problem of issue 14: output names that leave the output folder, unbounded work in
the loader, unusable images, numbers that make inf or NaN, bare Python exceptions, ``~`` and
``$VARIABLES`` in paths, and scenes that cannot fit the machine's memory.
"""

from __future__ import annotations

import os
import struct
import threading
import zlib
from pathlib import Path

import numpy as np
import OpenImageIO as oiio
import pytest

from bubble_render import budget, preflight
from bubble_render.errors import SceneError
from bubble_render.scene_file import (
    MAX_DEPTH,
    MAX_NODES,
    MAX_SCENE_BYTES,
    load_scene,
    parse_scene,
    parse_value,
    with_overrides,
)

ROOT = Path(__file__).resolve().parents[1]
ONE = "version: 1\nbubbles: {placed: [{center: [0, 0], radius: 0.5}]}\n"


def _refused(text: str, source: Path | None = Path("scene.yaml")) -> SceneError:
    """The error `parse_scene` raises for `text`, which must be one line."""
    with pytest.raises(SceneError) as caught:
        parse_scene(text, source=source)
    assert "\n" not in str(caught.value)
    return caught.value


def _refused_here(text: str) -> SceneError:
    """The error this machine's checks (`preflight.check_machine`) raise for the scene `text`,
    which loads."""
    scene = parse_scene(text, source=Path("scene.yaml"))
    with pytest.raises(SceneError) as caught:
        preflight.check_machine(scene)
    assert "\n" not in str(caught.value)
    return caught.value


def _laughs(levels: int) -> str:
    """A "billion laughs": each anchor holds ten aliases of the one before."""
    lines = ["l0: &l0 [ha, ha, ha, ha, ha, ha, ha, ha, ha, ha]"]
    lines += [f"l{n}: &l{n} [{', '.join([f'*l{n - 1}'] * 10)}]" for n in range(1, levels)]
    return "\n".join(lines) + "\n"


def _png_header(path: Path, width: int, height: int) -> None:
    """A PNG that opens as `width` x `height` 8-bit RGB, holding no pixel data."""

    def chunk(kind: bytes, data: bytes) -> bytes:
        crc = zlib.crc32(kind + data) & 0xFFFFFFFF
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", crc)

    header = struct.pack(">IIBBBBB", width, height, 8, 2, 0, 0, 0)
    idat = chunk(b"IDAT", zlib.compress(b""))
    path.write_bytes(b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", header) + idat + chunk(b"IEND", b""))


def _image(path: Path, value: float = 0.5, size: int = 64) -> Path:
    pixels = np.full((size, size, 3), value, np.float32)
    pixels[::2] *= 0.5  # some detail, so that a compressed file has data to cut short
    assert oiio.ImageBuf(pixels).write(str(path))
    return path


# --- 1. output names -----------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("name", "message"),
    [
        ("../../x.####", "'..'"),
        ("shots/../../x.####", "'..'"),
        ("/tmp/x.####", "must be relative"),
        ("shots//x.####", "empty path component"),
        ("shots/", "empty path component"),
        ("x\0y.####", "control characters"),
        ("x\ny.####", "control characters"),
        ("a" * 256 + "/x.####", "256 bytes long, the most is 255"),
        ("é" * 128 + "/x", "256 bytes long"),  # bytes of UTF-8, not characters
        ("~/x.####", "'~' is not expanded"),
        ("$HOME/x.####", "environment variables are not expanded"),
    ],
)
def test_an_output_name_must_stay_inside_the_output_folder(name, message):
    error = _refused(ONE + f"output: {{name: {name!r}}}\n".replace("'", '"'))
    assert error.key == "output.name" and error.line == 3
    assert message in error.message


def test_an_output_name_is_checked_with_the_widest_frame_number_and_extension():
    name = "a" * 190  # with ".0048.exr" 199 bytes, but frame 100000 makes ".100000.exr": 201
    assert parse_scene(ONE + f"output: {{name: {name}}}\n").output.name == name
    error = _refused(ONE + f"frames: {{count: 100000}}\noutput: {{name: {name}}}\n")
    assert error.key == "output.name" and "201 bytes" in error.message


@pytest.mark.parametrize("name", ["bubbles.####", "shots/take_%03d", "./still", "a.b/c d.####"])
def test_ordinary_output_names_pass(name):
    assert parse_scene(ONE + f"output: {{name: '{name}'}}\n").output.name == name


@pytest.mark.parametrize(
    ("directory", "message"),
    [
        ('""', "at least 1 character"),
        ('"a\\0b"', "control characters"),
        ("$HOME/renders", "environment variables are not expanded; let the shell expand them"),
        ("${HOME}/renders", "environment variables are not expanded"),
        ("~no-such-user-here/renders", "no such user's home"),
    ],
)
def test_a_bad_output_directory_is_refused(directory, message):
    error = _refused(ONE + f"output:\n  directory: {directory}\n")
    assert error.key == "output.directory" and (error.line, error.col) == (4, 14)
    assert message in error.message


def test_the_output_rules_hold_for_overrides_too():
    scene = parse_scene(ONE)
    with pytest.raises(SceneError, match=r"^overrides: output.name: cannot contain '\.\.'"):
        with_overrides(scene, {"output.name": "../x"})
    with pytest.raises(SceneError, match=r"output\.directory: control characters"):
        with_overrides(scene, {"output.directory": "a\0b"})


# --- 2. unbounded work in the loader -------------------------------------------------------------


def test_an_alias_bomb_is_refused_before_it_is_expanded():
    error = _refused(ONE + _laughs(9))
    assert f"more than {MAX_NODES} values once its aliases are expanded" in error.message
    # level n brings in (10^(n+2) - 1) / 9 values: 111 111 at l4, the first past 20 000, so the
    # refusal comes at l4's line, before the levels that would hold a billion are even read
    first_past = next(n for n in range(9) if (10 ** (n + 2) - 1) // 9 > MAX_NODES)
    assert error.line == 3 + first_past


def test_a_few_aliases_and_merge_keys_still_work():
    text = ONE + "render:\n  <<: &quick {spp: 4, max_depth: 5}\n  resolution: &size [64, 36]\n"
    scene = parse_scene(text)
    assert (scene.render.spp, scene.render.max_depth, scene.render.resolution) == (4, 5, (64, 36))


def test_an_alias_inside_its_own_anchor_is_refused():
    error = _refused(ONE + "render: &loop {lights: [*loop]}\n")
    assert "inside its own anchor" in error.message and (error.line, error.col) == (3, 25)


@pytest.mark.parametrize(
    "nesting",
    [
        "x: " + "[" * 100_000 + "]" * 100_000,  # flow: the composer would recurse 100 000 deep
        "".join(f"{' ' * level}k{level}:\n" for level in range(2000)),  # block
    ],
    ids=["flow", "block"],
)
def test_deep_nesting_is_refused_as_it_is_parsed(nesting):
    error = _refused(ONE + nesting)
    assert f"nested deeper than {MAX_DEPTH} levels" in error.message
    # at the collection that passes the limit, some MAX_DEPTH brackets into line 3 (flow) or
    # lines into the file (block), not after the 100 000 brackets or 2000 lines are read
    steps_in = error.col - 3 if nesting.startswith("x: ") else error.line - 3
    assert MAX_DEPTH - 2 <= steps_in <= MAX_DEPTH + 2


@pytest.mark.parametrize(
    ("value", "message"),
    [
        ("9" * 5000, "(5000 characters) as int"),  # past Python's int conversion limit
        ("+_", "cannot read '+_' as int"),  # ruamel's resolver takes it for an int
        ("0x_", "cannot read '0x_' as int"),
        ("!!int abc", "cannot read 'abc' as int"),
        ("!!float abc", "cannot read 'abc' as float"),
        ("!!bool maybe", "cannot read 'maybe' as bool"),
    ],
)
def test_scalars_python_cannot_convert_are_yaml_errors_with_a_position(value, message):
    error = _refused(ONE + f"seed: {value}\n")
    assert (error.line, error.col) == (3, 7)
    assert error.message.startswith("not valid YAML: ") and message in error.message


def test_a_control_character_is_a_yaml_error_with_a_position():
    error = _refused(ONE + "seed: 1\x07\n")
    assert (error.line, error.col) == (3, 8) and "#x0007" in error.message


def test_command_line_values_are_guarded_alike():
    with pytest.raises(SceneError, match="nested deeper than"):
        parse_value("[" * 1000)
    with pytest.raises(SceneError, match="once its aliases are expanded"):
        parse_value("[" + ", ".join(["&a [1, 2, 3, 4, 5, 6, 7, 8, 9, 10]"] + ["*a"] * 3000) + "]")
    with pytest.raises(SceneError, match=r"^command line: .*\(5000 characters\) is not a YAML"):
        parse_value("9" * 5000)


@pytest.fixture
def fifo(tmp_path):
    path = tmp_path / "scene.fifo"
    os.mkfifo(path)
    return path


@pytest.mark.parametrize(
    ("make", "message"),
    [
        (lambda tmp, fifo: Path("/dev/zero"), "it is a character device, not a regular file"),
        (lambda tmp, fifo: fifo, "it is a FIFO, not a regular file"),
        (lambda tmp, fifo: tmp, "it is a directory, not a regular file"),
        (lambda tmp, fifo: tmp / "missing.yaml", "No such file or directory"),
        (lambda tmp, fifo: tmp / ("a" * 300 + ".yaml"), "File name too long"),
    ],
    ids=["device", "fifo", "directory", "missing", "long-name"],
)
def test_only_a_regular_scene_file_is_read(tmp_path, fifo, make, message):
    refusals: list[BaseException] = []

    def load() -> None:
        try:
            load_scene(make(tmp_path, fifo))
        except BaseException as error:
            refusals.append(error)

    # a FIFO with no writer would block its reader for ever: the load runs beside the test, so
    # that a blocked one fails here (a watchdog, generous on any machine, not a timing)
    loader = threading.Thread(target=load, daemon=True)
    loader.start()
    loader.join(timeout=60)
    assert not loader.is_alive(), "reading the scene file blocked"
    [error] = refusals
    assert isinstance(error, SceneError) and "cannot read the scene file" in error.message
    assert message in error.message


def test_a_scene_file_larger_than_the_limit_is_refused_unread(tmp_path):
    path = tmp_path / "scene.yaml"
    path.write_text(ONE + "#" * MAX_SCENE_BYTES + "\n")
    with pytest.raises(SceneError, match=r"larger than 64 KiB, the most that is read"):
        load_scene(path)


def test_a_scene_file_that_is_not_utf8_is_refused(tmp_path):
    path = tmp_path / "scene.yaml"
    path.write_bytes(ONE.encode() + b"\xff\xfe\n")
    with pytest.raises(SceneError, match=r"not UTF-8 text \(byte "):
        load_scene(path)


# --- 3. image inputs -----------------------------------------------------------------------------

IMAGE_KEYS = {
    "render.background": "render:\n  background: {}\n",
    "render.environment.image": "render:\n  environment:\n    image: {}\n",
}


def _refused_image(tmp_path: Path, key: str, image: str) -> SceneError:
    path = tmp_path / "scene.yaml"
    path.write_text(ONE + IMAGE_KEYS[key].format(image))
    with pytest.raises(SceneError) as caught:  # the path's form as it loads, the file after
        preflight.check_machine(load_scene(path))
    assert caught.value.key == key and caught.value.line == 3 + key.count(".")
    assert "\n" not in str(caught.value)
    return caught.value


@pytest.mark.parametrize("key", IMAGE_KEYS)
def test_an_image_too_large_by_its_header_is_refused_before_decoding(tmp_path, monkeypatch, key):
    monkeypatch.setattr(preflight, "MAX_IMAGE_VALUES", 10_000)
    whole = _image(tmp_path / "whole.exr").read_bytes()  # 64x64x3: 12 288 values
    (tmp_path / "cut.exr").write_bytes(whole[: len(whole) // 2])  # refused unread, by its size
    error = _refused_image(tmp_path, key, "cut.exr")
    assert "64x64 pixels of 3 channels, 0 million values" in error.message
    assert "an image may hold at most 0.01 million" in error.message


@pytest.mark.parametrize("key", IMAGE_KEYS)
def test_an_image_header_claiming_a_huge_size_is_refused_before_decoding(tmp_path, key):
    _png_header(tmp_path / "plate.png", 20_000, 20_000)
    error = _refused_image(tmp_path, key, "plate.png")
    assert "plate.png' is not readable: " in error.message  # OpenImageIO's own header check


@pytest.mark.parametrize("key", IMAGE_KEYS)
@pytest.mark.parametrize("suffix", [".jpg", ".png", ".exr"])
def test_a_truncated_image_is_refused(tmp_path, key, suffix):
    whole = _image(tmp_path / f"whole{suffix}").read_bytes()
    (tmp_path / f"cut{suffix}").write_bytes(whole[: len(whole) * 2 // 3])
    error = _refused_image(tmp_path, key, f"cut{suffix}")
    assert f"cut{suffix}" in error.message and "truncated or damaged" in error.message


@pytest.mark.parametrize("key", IMAGE_KEYS)
@pytest.mark.parametrize("value", [np.nan, np.inf])
def test_an_image_with_non_finite_pixels_is_refused(tmp_path, key, value):
    pixels = np.full((8, 8, 3), 0.5, np.float32)
    pixels[3, 4, 1] = value
    assert oiio.ImageBuf(pixels).write(str(tmp_path / "plate.exr"))
    error = _refused_image(tmp_path, key, "plate.exr")
    assert "plate.exr' has non-finite pixels (NaN or infinity)" in error.message


@pytest.mark.parametrize("key", IMAGE_KEYS)
def test_an_image_must_be_a_regular_file(tmp_path, fifo, key):
    (tmp_path / "folder.png").mkdir()
    assert (
        "is a directory, not a regular file" in _refused_image(tmp_path, key, "folder.png").message
    )
    assert "is a FIFO, not a regular file" in _refused_image(tmp_path, key, fifo.name).message


@pytest.mark.parametrize("key", IMAGE_KEYS)
def test_an_image_path_too_long_is_refused(tmp_path, key):
    error = _refused_image(tmp_path, key, "a" * 5000 + ".png")
    assert "the path is 5004 bytes long, the most is 4095" in error.message
    error = _refused_image(tmp_path, key, "a" * 300 + ".png")
    assert "304 bytes long, the most is 255" in error.message


@pytest.mark.parametrize("suffix", [".jpg", ".png", ".exr"])
def test_a_whole_image_passes(tmp_path, suffix):
    _image(tmp_path / f"plate{suffix}")
    path = tmp_path / "scene.yaml"
    path.write_text(
        ONE + f"render: {{background: plate{suffix}, environment: {{image: plate{suffix}}}}}\n"
    )
    assert load_scene(path).render.background == f"plate{suffix}"


# --- 4. numbers with a physical range ------------------------------------------------------------


@pytest.mark.parametrize(
    ("addition", "key", "message"),
    [
        ("render: {camera: {position: [0, 0, 1e308]}}", "render.camera.position[2]", "100000"),
        ("simulation: {surface: 1e6}", "simulation.surface", "100000"),
        ("render: {exposure: 1000}", "render.exposure", "less than or equal to 30"),
        ("render: {exposure: -31}", "render.exposure", "greater than or equal to -30"),
        (
            "render: {lights: [{type: disc, position: [0, 5, 0], intensity: 1e39}]}",
            "render.lights[0].intensity",
            "less than or equal to 1000000",
        ),
        (
            "render: {lights: [{type: disc, position: [0, 5, 0], color: [1e7, 1, 1]}]}",
            "render.lights[0].color[0]",
            "1000000",
        ),
        ("render: {environment: {intensity: 1e39}}", "render.environment.intensity", "1000000"),
        ("render: {background_distance: 1e39}", "render.background_distance", "100000"),
        ("render: {camera: {focus_distance: 1e-9}}", "render.camera.focus_distance", "1e-05"),
        ("render: {water: {metres_per_unit: 1e9}}", "render.water.metres_per_unit", "1000"),
        ("render: {environment: {rotation: 1e30}}", "render.environment.rotation", "360"),
        ("frames: {fps: 1e-300}", "frames.fps", "0.001"),
        ("simulation: {zeta: 1e300}", "simulation.zeta", "1000"),
        ("simulation: {contact_time: 1e300}", "simulation.contact_time", "from 0 to 1e6"),
        (
            "render: {camera: {position: [0, 0, 1e-7], target: [0, 0, 0]}}",
            "render.camera",
            "position and target must differ (by 1e-05 or more)",
        ),
    ],
)
def test_every_number_has_a_physical_range(addition, key, message):
    error = _refused(ONE + addition + "\n")
    assert error.key == key and message in error.message


def test_a_tiny_radius_is_refused_and_a_negative_one_named_so():
    tiny = _refused("version: 1\nbubbles: {placed: [{center: [0, 0], radius: 1e-9}]}\n")
    assert tiny.key == "bubbles.placed[0].radius" and "1e-05 or more" in tiny.message
    negative = _refused("version: 1\nbubbles: {placed: [{center: [0, 0], radius: -1}]}\n")
    assert "greater than 0" in negative.message


def test_the_union_key_path_names_the_key_alone():
    assert _refused(ONE + "simulation: {contact_time: -1}\n").key == "simulation.contact_time"


@pytest.mark.parametrize("path", sorted((ROOT / "scenes").rglob("*.yaml")), ids=lambda p: p.name)
def test_shipped_scenes_lie_inside_every_range(path):
    assert load_scene(path).version == 1


# --- 5. no bare Python exceptions ----------------------------------------------------------------


def test_an_unknown_key_from_a_merge_points_at_the_merge():
    text = "base: &base {spp: 4, bogus: 1}\n" + ONE + "render:\n  <<: *base\n"
    error = _refused(text)
    assert (error.line, error.col, error.key) == (5, 3, "render.bogus")
    assert "unknown key" in error.message


@pytest.mark.parametrize(
    ("addition", "key", "message"),
    [
        ("render: {spp: true}", "render.spp", "Input should be a valid integer"),
        ("render: {resolution: [true, 64]}", "render.resolution[0]", "valid integer"),
        ("render: {exposure: false}", "render.exposure", "Input should be a valid number"),
        ("frames: {fps: true}", "frames.fps", "valid number"),
        ("render: {camera: {position: [0, true, 9]}}", "render.camera.position[1]", "number"),
        ("simulation: {contact_time: true}", "simulation.contact_time", "seconds or 'auto'"),
        ("seed: true", "seed", "valid integer"),
        ("render: {spp: '64'}", "render.spp", "valid integer"),
    ],
)
def test_booleans_and_strings_are_never_numbers(addition, key, message):
    error = _refused(ONE + addition + "\n")
    assert error.key == key and message in error.message


def test_version_true_is_not_version_1():
    error = _refused("version: true\nbubbles: {placed: []}\n")
    assert error.key == "version" and "not true or false" in error.message


def test_lists_still_fill_tuples_and_ints_still_fill_floats():
    scene = parse_scene(ONE + "render: {resolution: [64, 36], camera: {position: [0, 1, 9]}}\n")
    assert scene.render.resolution == (64, 36)
    assert scene.render.camera.position == (0.0, 1.0, 9.0)


def test_overrides_refuse_booleans_too():
    with pytest.raises(SceneError, match=r"^overrides: render.spp: Input should be a valid"):
        with_overrides(parse_scene(ONE), {"render.spp": True})


def test_a_key_with_a_newline_stays_on_one_line():
    error = _refused(ONE + '"a\\nb": 1\n')
    assert error.key == "'a\\nb'" and "unknown key" in error.message
    with pytest.raises(SceneError) as caught:
        with_overrides(parse_scene(ONE), {"render.a\nb": 1})
    assert "\n" not in str(caught.value)


def test_source_is_not_a_key_of_the_file():
    error = _refused(ONE + "source: /etc/passwd\n")
    assert error.key == "source" and "unknown key" in error.message


# --- 6. ~ and $VARIABLES in paths ----------------------------------------------------------------


@pytest.fixture
def home(tmp_path, monkeypatch):
    folder = tmp_path / "home"
    folder.mkdir()
    monkeypatch.setenv("HOME", str(folder))
    return folder


def test_a_leading_tilde_is_expanded_in_the_output_directory(home):
    scene = parse_scene(ONE + "output: {directory: ~/renders/shot}\n")
    assert scene.output.directory == str(home / "renders" / "shot")
    assert with_overrides(scene, {"output.directory": "~/b"}).output.directory == str(home / "b")


@pytest.mark.parametrize("key", IMAGE_KEYS)
def test_a_leading_tilde_is_expanded_in_input_paths(tmp_path, home, key):
    _image(home / "plate.png")
    path = tmp_path / "scene.yaml"
    path.write_text(ONE + IMAGE_KEYS[key].format("~/plate.png"))
    scene = load_scene(path)
    assert scene.resolve_input("~/plate.png") == home / "plate.png"


@pytest.mark.parametrize("key", IMAGE_KEYS)
@pytest.mark.parametrize("image", ["$HOME/plate.png", "${HOME}/plate.png", "plates/$X.png"])
def test_variables_in_input_paths_are_refused(tmp_path, key, image):
    error = _refused_image(tmp_path, key, image)
    assert "environment variables are not expanded; let the shell expand them" in error.message


# --- 7. memory -----------------------------------------------------------------------------------


@pytest.fixture
def small_machine(monkeypatch):
    """A machine of 8 GB, whatever this one has."""
    monkeypatch.setattr(budget, "physical_memory", lambda: 8_000_000_000)


def test_a_scene_too_large_for_the_machine_is_refused_with_the_estimate(small_machine):
    error = _refused_here(ONE + "render:\n  resolution: [16384, 16384]\n")
    assert (error.line, error.col, error.key) == (4, 15, "render.resolution")
    assert error.message.startswith("needs about 132 GB of memory, this machine has 8.0 GB: ")
    assert "lower render.resolution (frames of 16384x16384 pixels: 132 GB)" in error.message


@pytest.mark.parametrize(
    ("addition", "key", "advice"),
    [
        (
            "bubbles:\n  random: {count: 1000000, radius: [0.01, 0.02], region: [[-9, -9], [9, 9]]}"
            "\nsimulation: {contour_points: 4096}\nmesh: {level_of_detail: true}",
            "bubbles",
            "use fewer bubbles or lower simulation.contour_points",
        ),
        (
            "bubbles:\n  random: {count: 100000, radius: [0.01, 0.02], region: [[-9, -9], [9, 9]]}"
            "\nmesh: {profile_points: 200, segments: 200}",
            "mesh",
            "turn on mesh.level_of_detail",
        ),
    ],
)
def test_the_refusal_names_the_largest_part(small_machine, addition, key, advice):
    error = _refused_here("version: 1\n" + addition + "\n")
    assert error.key == key and advice in error.message


def test_the_bubbles_sources_will_release_are_held_to_the_budget(small_machine):
    """A scene that starts with no bubble but releases ten thousand a step for a thousand
    frames holds ten million bubbles by its end: refused before it runs, as the same number
    placed or random would be."""
    source = (
        "{name: flood, shape: box, center: [0, -5], size: [8, 1], rate: 10000, "
        "radius: {distribution: uniform, range: [0.01, 0.02]}}"
    )
    text = (
        f"version: 1\nframes: {{count: 1000}}\nbubbles:\n  sources: [{source}]\n"
        "simulation: {contour_points: 512, bottom: -6, surface: 1000}\n"
        "mesh: {level_of_detail: true}\n"
    )
    error = _refused_here(text)
    assert error.key == "bubbles" and "use fewer bubbles" in error.message
    assert "10000000 bubbles" in error.message  # 10 000 a step over the 1000 steps of the frames


def test_overrides_are_held_to_the_budget(small_machine):
    with pytest.raises(SceneError, match=r"^overrides: render.resolution: needs about"):
        preflight.check_machine(
            with_overrides(parse_scene(ONE), {"render.resolution": [16384, 16384]})
        )


def test_a_machine_that_does_not_say_its_memory_refuses_nothing(monkeypatch):
    monkeypatch.setattr(budget, "physical_memory", lambda: None)
    preflight.check_machine(parse_scene(ONE + "render: {resolution: [16384, 16384]}\n"))


def test_the_estimate_counts_the_samples_of_one_call():
    paper = parse_scene(ONE + "render: {resolution: [640, 360], spp: 64}\n")
    assert (budget.estimate(paper).samples_per_call, budget.estimate(paper).calls_per_frame) == (
        640 * 360 * 64,
        1,
    )
    blurred = with_overrides(paper, {"render.motion_blur.shutter": 0.5})
    assert budget.estimate(blurred).samples_per_call == 640 * 360 * 8
    assert "million samples per call, 8 per frame" in budget.estimate(blurred).description


@pytest.mark.parametrize("path", sorted((ROOT / "scenes").rglob("*.yaml")), ids=lambda p: p.name)
def test_shipped_scenes_are_far_below_any_machine(path):
    assert budget.estimate(load_scene(path)).bytes < 1_500_000_000
