"""A real shot: true scale, motion blur, depth of field, light from the plate, plate framing."""

from __future__ import annotations

import copy
import os

import numpy as np
import OpenImageIO as oiio
import pytest
from published import refract

from bubble_render.output import frame_paths
from bubble_render.pipeline import run
from bubble_render.render.camera import camera_at
from bubble_render.render.images import read_exr
from bubble_render.render.plate import fit_to_view, load_plate
from bubble_render.scene import Scene

WIDTH, HEIGHT = 96, 64


def _scene(tmp_path, mode="paper", **sections) -> dict:
    """A one-bubble scene as data: paper units (radius 0.5) or realistic metres (0.5 mm)."""
    unit = 1.0 if mode == "paper" else 1e-3
    data = {
        "version": 1,
        "seed": 3,
        "frames": {"count": 3},
        "bubbles": {"placed": [{"center": [0.0, 0.0], "radius": 0.5 * unit}]},
        "simulation": {"mode": mode, "swing_sigma": 0.0},
        "render": {
            "resolution": [WIDTH, HEIGHT],
            "spp": 16,
            "max_depth": 12,
            "camera": {"fov": 30, "position": [0, 0, 8 * unit], "target": [0, 0, 0]},
        },
        "output": {"directory": str(tmp_path / "out"), "formats": ["exr"], "meshes": False},
    }
    for section, values in sections.items():
        data.setdefault(section, {}).update(values)
    return data


def _render(data: dict, variant: str, frame: int = 1) -> dict[str, np.ndarray]:
    scene = Scene.model_validate(data)
    list(run(scene, [frame], "all", variant))
    return read_exr(frame_paths(scene, frame)["exr"])[1]


def _scaled(data: dict, factor: float) -> dict:
    """The same scene with every length multiplied by `factor`."""
    data = copy.deepcopy(data)
    for bubble in data["bubbles"]["placed"]:
        bubble["center"] = [factor * c for c in bubble["center"]]
        bubble["radius"] *= factor
    camera = data["render"]["camera"]
    camera["position"] = [factor * c for c in camera["position"]]
    camera["target"] = [factor * c for c in camera["target"]]
    render = data["render"]
    render["background_distance"] = factor * render["background_distance"]
    for light in render.get("lights", []):
        light["position"] = [factor * c for c in light["position"]]
        light["size"] *= factor
    water = render.get("water")
    if water:
        water["metres_per_unit"] /= factor
    simulation = data["simulation"]
    for key in ("surface", "bottom"):
        simulation[key] = factor * simulation[key]
    return data


@pytest.mark.parametrize("mode", ["paper", "realistic"])
def test_a_scene_and_the_same_scene_a_thousand_times_larger_render_the_same(
    tmp_path, variant, mode
):
    unit = 1.0 if mode == "paper" else 1e-3
    data = _scene(
        tmp_path,
        mode,
        frames={"count": 1},  # the initial state: the physics of metre-sized bubbles plays no part
        simulation={"mode": mode, "swing_sigma": 0.0, "surface": 10 * unit, "bottom": -10 * unit},
        render={
            "background_distance": 4 * unit,
            "motion_blur": {"shutter": 0.0},
            "water": {"absorption": True, "metres_per_unit": 0.05 / unit},
            "lights": [{"type": "disc", "position": [0, 6 * unit, 2 * unit], "size": unit}],
        },
    )
    small = _render(data, variant)
    large = _render(
        {**_scaled(data, 1000.0), "output": _elsewhere(data, tmp_path / "large")}, variant
    )
    reseeded = _render({**data, "seed": 4, "output": _elsewhere(data, tmp_path / "seed")}, variant)
    covered = small["A"] > 0
    assert covered.mean() > 0.05
    for channel in "RGB":
        # the same numbers reach Mitsuba, up to the last bit of a float32 coordinate (which sends
        # a few paths elsewhere): far below the noise of another seed
        error = np.abs(small[channel] - large[channel]).mean()
        noise = np.abs(small[channel] - reseeded[channel]).mean()
        assert error < 0.4 * noise, (channel, error, noise)
    assert np.abs(small["A"] - large["A"]).max() < 1e-3
    np.testing.assert_allclose(large["Z"][covered], 1000.0 * small["Z"][covered], rtol=1e-4)


def _elsewhere(data: dict, directory) -> dict:
    return {**data["output"], "directory": str(directory)}


def _band_start(angle_degrees: float) -> float:
    """Impact parameter b (in radii) where the deflection through an air sphere in water,
    ``2 (asin(b / 0.75) - asin b)``, equals the angle: the backlight shows out to there."""
    b = np.linspace(0.0, 0.75, 200_001)
    deflection = 2.0 * (np.arcsin(b / 0.75) - np.arcsin(b))
    return float(np.interp(np.radians(angle_degrees), deflection, b))


def _traced_deflection(b: float, ratio: float = 0.75) -> float:
    """Deflection (rad) of a ray at impact parameter `b` through a unit sphere of relative index
    `ratio`, traced with the vector form of Snell's law at both surfaces."""
    direction = np.array([0.0, -1.0])
    entry = np.array([b, np.sqrt(1 - b * b)])
    inside = refract(direction, entry, 1 / ratio)
    exit_ = entry - 2 * (entry @ inside) * inside
    out = refract(inside, -exit_, ratio)
    return float(np.arccos(np.clip(out @ direction, -1, 1)))


def test_reference_deflection_formula_is_snells_law_and_gives_the_measured_band():
    """Checks the band test's reference, not the package: the closed form
    ``2 (asin(b / 0.75) - asin b)`` that `_band_start` inverts is the deflection a ray traced
    with Snell's law through a sphere of relative index 0.75 gets, up to the
    total-internal-reflection limit at b = 0.75, and it puts the edge of the band a backlight
    of half-angle 33 degrees shows at the b = 0.60 measured in shared/notes/measured-2.md. The
    closed form and its inversion are easy to get subtly wrong (a sign, a factor of 2, the
    ratio upside down), and the render test alone would only say that renderer and reference
    disagree."""
    for b in (0.1, 0.4, 0.7, 0.749):
        formula = 2 * (np.arcsin(b / 0.75) - np.arcsin(b))
        assert _traced_deflection(b) == pytest.approx(formula, rel=1e-9)
    assert _band_start(33.0) == pytest.approx(0.60, abs=0.01)


# off the scene's origin, half a metre is 1000 bubble radii: the band must not care where it is
@pytest.mark.parametrize(("angle", "offset"), [(20.0, 0.0), (33.0, 0.0), (20.0, 0.5)])
def test_a_backlit_half_millimetre_bubble_darkens_where_the_deflection_says(
    tmp_path, variant, angle, offset
):
    radius, distance = 0.5e-3, 0.4  # the backlight 40 cm behind: the bubble is a point to it
    shift = [offset, offset, 0.0]
    size = 256 if variant.startswith("llvm") else 160
    black = tmp_path / "black.exr"
    assert oiio.ImageBuf(np.zeros((8, 8, 3), np.float32)).write(str(black))
    data = _scene(
        tmp_path,
        "realistic",
        bubbles={"placed": [{"center": shift[:2], "radius": radius}]},
        simulation={"mode": "realistic", "swing_sigma": 0.0, "surface": offset + 0.1},
        render={
            "resolution": [size, size],
            "spp": 64,
            "max_depth": 12,
            # narrow: camera rays are parallel to within a degree
            "camera": {
                "fov": 2.0,
                "position": [offset, offset, 0.05],
                "target": shift,
            },
            "background": str(black),
            "background_distance": 1.0,
            "motion_blur": {"shutter": 0.0},
            "environment": {"intensity": 0.0},
            "lights": [
                {
                    "type": "disc",
                    "position": [offset, offset, -distance],
                    "target": shift,
                    "size": distance * np.tan(np.radians(angle)),
                    "color": [1, 1, 1],
                    "intensity": 1.0,
                }
            ],
        },
    )
    image = _render(data, variant)
    row = image["R"][size // 2]
    pixel_radius = radius / (0.05 * np.tan(np.radians(1.0))) * size / 2
    b = (np.arange(size) + 0.5 - size / 2) / pixel_radius
    inside = (b > 0) & (b < 0.75)
    centre = row[inside][:3].mean()
    measured = b[inside][np.argmax(row[inside] < centre / 2)]
    assert abs(measured - _band_start(angle)) < 0.02, (measured, _band_start(angle))


def _support(alpha: np.ndarray, axis: int) -> int:
    """Pixels along `axis` that any bubble covers at all."""
    return int(np.count_nonzero(alpha.max(axis=axis) > 1e-3))


def test_motion_blur_stretches_alpha_by_shutter_times_travel_and_keeps_its_area(tmp_path, variant):
    rise, steps = 0.5, 16  # paper mode: scene units per step, one step a frame
    sharp = _render(_scene(tmp_path, simulation={"rise_speed": rise, "swing_sigma": 0}), variant, 2)
    pixels_per_unit = WIDTH / (2 * 8 * np.tan(np.radians(15)))
    for shutter in (0.5, 1.0):
        data = _scene(
            tmp_path,
            simulation={"rise_speed": rise, "swing_sigma": 0},
            render={"motion_blur": {"shutter": shutter, "steps": steps}, "spp": 32},
        )
        blurred = _render(data, variant, 2)
        # the JIT tracer spreads each state's samples over its share of the shutter: the whole
        # shutter's travel; the scalar variant renders the states' own times, the first and
        # the last half a state in from the shutter's ends
        covered = 1.0 if variant != "scalar_rgb" else (steps - 1) / steps
        travel = shutter * rise * covered * pixels_per_unit
        assert abs(_support(blurred["A"], 1) - (_support(sharp["A"], 1) + travel)) <= 1.5
        assert _support(blurred["A"], 0) == _support(sharp["A"], 0)  # nothing sideways
        # the shutter is centred on the frame: the streak's centre is the bubble's position
        rows = np.arange(HEIGHT)
        centre = (blurred["A"].sum(axis=1) * rows).sum() / blurred["A"].sum()
        sharp_centre = (sharp["A"].sum(axis=1) * rows).sum() / sharp["A"].sum()
        assert abs(centre - sharp_centre) < 0.3
        assert abs(blurred["A"].sum() / sharp["A"].sum() - 1) < 0.03


@pytest.mark.parametrize("steps", [1, 4])
def test_a_streak_is_continuous_whatever_the_number_of_states(tmp_path, steps):
    """A bubble travelling several times its diameter while the shutter is open draws one even
    streak: its coverage, row by row along the travel, is the same wherever the whole width
    of the disc has swept past, as a disc moved continuously gives (`steps` copies of a
    sharp disc would leave gaps between them). JIT variants: each sample has its own time."""
    rise = 3.0  # paper units a step, one step a frame; the bubble's diameter is 1
    data = _scene(
        tmp_path,
        simulation={"rise_speed": rise, "swing_sigma": 0},
        render={"motion_blur": {"shutter": 1.0, "steps": steps}, "spp": 64, "max_depth": 4},
    )
    data["render"]["camera"] = {"fov": 60, "position": [0, 0, 16], "target": [0, 0, 0]}
    alpha = _render(data, "llvm_ad_rgb", 2)["A"]
    sharp_data = copy.deepcopy(data)
    sharp_data["render"]["motion_blur"] = {"shutter": 0.0}
    sharp_data["output"]["directory"] = str(tmp_path / "sharp")
    sharp = _render(sharp_data, "llvm_ad_rgb", 2)["A"]
    diameter = _support(sharp, 1)
    rows = alpha.sum(axis=1)
    covered = np.flatnonzero(rows > 1e-3)
    # a continuous sweep: flat where the whole disc has passed, between a diameter in from
    # each end of the streak
    middle = rows[covered[0] + diameter + 1 : covered[-1] - diameter]
    assert len(middle) >= 4
    assert middle.std() / middle.mean() < 0.08
    # and the same coverage in all: the disc's area
    assert abs(alpha.sum() / sharp.sum() - 1) < 0.03


def test_a_closed_shutter_ignores_the_steps_and_renders_the_sharp_frame(tmp_path, variant):
    data = _scene(tmp_path, "realistic", render={"motion_blur": {"shutter": 0, "steps": 8}})
    closed = _render(data, variant, 2)
    data = _scene(tmp_path, "realistic", render={"motion_blur": {"shutter": 0, "steps": 1}})
    data["output"]["directory"] = str(tmp_path / "one-step")
    one_step = _render(data, variant, 2)
    for channel, values in closed.items():
        np.testing.assert_array_equal(values, one_step[channel], err_msg=channel)


def test_realistic_mode_blurs_by_default_and_the_header_counts_every_sample(tmp_path, variant):
    far = {"fov": 30, "position": [0, 0, 0.05], "target": [0, 0, 0]}  # 2 mm bubble, 7 px wide
    data = _scene(tmp_path, "realistic", render={"spp": 10, "camera": far})
    data["bubbles"]["placed"][0]["radius"] = 1e-3
    scene = Scene.model_validate(data)
    assert scene.shutter == 0.5 and scene.render.motion_blur.steps == 8
    list(run(scene, [2], "all", variant))
    spec, channels = read_exr(frame_paths(scene, 2)["exr"])
    assert spec.get_int_attribute("bubble_render:spp") == 16  # 8 states of 2 samples
    blurred = channels["A"]
    data["render"]["motion_blur"] = {"shutter": 0.0}
    sharp = _render({**data, "output": _elsewhere(data, tmp_path / "sharp")}, variant, 2)["A"]
    # from rest it reaches about 0.2 m/s within the frame: several diameters a frame
    assert _support(blurred, 1) > 2 * _support(sharp, 1)
    assert _support(blurred, 0) <= _support(sharp, 0) + 2


def _frame_render(data: dict, plate: np.ndarray, variant: str):
    """Frame 1 of a scene straight from the renderer: its beauty before any compositing."""
    from bubble_render.render.lighting import environment_pixels
    from bubble_render.render.sequence import SequenceRenderer
    from bubble_render.sim.mesh import build_meshes
    from bubble_render.sim.simulate import initial_bubbles

    scene = Scene.model_validate(data)
    camera = camera_at(scene)
    sky = environment_pixels(scene, plate, camera)
    renderer = SequenceRenderer(scene, camera, plate, sky, variant)
    meshes = build_meshes(initial_bubbles(scene, np.random.default_rng(0)), 45, 36)
    return renderer.render(meshes, seed=1)


def _rising_bubble(tmp_path, steps: int):
    """A llvm renderer of one bubble of radius 0.5 at the origin, a shutter open the whole frame
    in `steps` states; the bubble's mesh, and its motion: rising 2 units a frame."""
    from bubble_render.render.lighting import environment_pixels
    from bubble_render.render.sequence import SequenceRenderer
    from bubble_render.sim.mesh import build_meshes
    from bubble_render.sim.simulate import initial_bubbles
    from bubble_render.sim.trajectory import FrameMotion

    blur = {"shutter": 1.0, "steps": steps}
    data = _scene(tmp_path, render={"motion_blur": blur, "spp": 32})
    data["render"]["camera"] = {"fov": 40, "position": [0, 0, 9], "target": [0, 0, 0]}
    scene = Scene.model_validate(data)
    plate = np.full((HEIGHT, WIDTH, 3), 0.3, dtype=np.float32)
    camera = camera_at(scene)
    renderer = SequenceRenderer(
        scene, camera, plate, environment_pixels(scene, plate, camera), "llvm_ad_rgb"
    )
    [mesh] = build_meshes(initial_bubbles(scene, np.random.default_rng(0)), 45, 36)
    rising = FrameMotion(np.array([[0.0, 2.0, 0.0]]), np.array([[0.0, 2.0, 0.0]]))
    return renderer, mesh, rising


def test_a_bubble_changes_its_shape_across_the_shutter_towards_its_neighbouring_frames(tmp_path):
    """A round bubble that was 1.6 times as wide a frame before, and is round again a frame after,
    shows the width it passes through: the streak's trailing end (the earlier times, below, as
    it rises) is wider than its leading end; given no neighbours, both ends are alike."""
    from bubble_render.sim.bubble_mesh import BubbleMesh

    renderer, mesh, rising = _rising_bubble(tmp_path, 8)
    centre = mesh.vertices.mean(axis=0)
    wide = BubbleMesh(
        mesh.bubble_id,
        (centre + (mesh.vertices - centre) * np.array([1.6, 1.0, 1.0])).astype(np.float32),
        mesh.faces,
        mesh.normals,
    )

    def widths(neighbours):
        alpha = renderer.render([mesh], seed=3, motion=rising, neighbours=neighbours).coverage
        rows = np.flatnonzero(alpha.max(axis=1) > 1e-3)
        quarter = (rows[-1] - rows[0]) // 4
        # rows grow downwards: the last rows are the streak's lower, earlier end
        leading = alpha[rows[0] : rows[0] + quarter].sum(axis=1).max()
        trailing = alpha[rows[-1] - quarter : rows[-1] + 1].sum(axis=1).max()
        return leading, trailing

    leading, trailing = widths(([wide], [mesh]))
    assert trailing > 1.15 * leading  # at -7/16 of a frame, 1 + 0.6 * 7/16 = 1.26 times
    leading, trailing = widths(None)
    assert trailing == pytest.approx(leading, rel=0.1)


@pytest.mark.parametrize("steps", [1, 8, 32])
def test_every_sub_frame_state_is_traced_in_one_launch(tmp_path, steps):
    """However many sub-frame states a blurred frame has, its pixels are traced by one launch
    of the tracer's kernel (the states laid apart in one mesh), and the streak still covers
    each pixel for the share of the shutter the bubble spends there."""
    import drjit as dr

    # 2 units a frame across a bubble of radius 0.5: its streak is 3 diameters long
    renderer, mesh, rising = _rising_bubble(tmp_path, steps)
    dr.set_flag(dr.JitFlag.KernelHistory, True)
    try:
        dr.kernel_history()  # clear
        frame = renderer.render([mesh], seed=3, motion=rising)
        launches = [
            kernel
            for kernel in dr.kernel_history()
            if kernel["type"] == dr.KernelType.JIT and kernel["operation_count"] > 500
        ]
    finally:
        dr.set_flag(dr.JitFlag.KernelHistory, False)
    assert len(launches) == 1
    # the streak's middle: the bubble's 1-unit width crosses a pixel column for 1/2 of the
    # shutter's 2 units of travel
    column = frame.coverage[:, WIDTH // 2]
    rows = np.flatnonzero(column > 1e-3)
    middle = column[rows[0] + len(rows) // 3 : rows[-1] - len(rows) // 3]
    assert middle.mean() == pytest.approx(0.5, abs=0.06)


@pytest.mark.parametrize("water", [False, True])
def test_thin_lens_softens_the_bubble_edge_and_keeps_the_plate_sharp(tmp_path, variant, water):
    plate = np.random.default_rng(1).uniform(0.1, 0.9, (HEIGHT, WIDTH, 3)).astype(np.float32)
    edges = {}
    for aperture in (0.0, 0.15):
        camera = {"fov": 30, "position": [0, 0, 8], "aperture": aperture, "focus_distance": 4.0}
        data = _scene(tmp_path, render={"camera": camera, "water": {"absorption": water}})
        frame = _frame_render(data, plate, variant)
        alpha = frame.coverage
        edges[aperture] = np.count_nonzero((alpha > 0.05) & (alpha < 0.95))
        # lens rays at the frame's border still meet the plate (none of them is a bubble)
        border = np.r_[alpha[0], alpha[-1], alpha[:, 0], alpha[:, -1]]
        assert not border.any()
        if variant != "scalar_rgb":
            # the footage is not refocused: where no bubble is, the beauty is the plate itself
            # (scalar_rgb path traces the plate through the lens: README, "Depth of field")
            # (a sample on a texel's very edge may round to its neighbour: a pixel in thousands)
            clear = alpha == 0
            exact = np.isclose(frame.beauty[clear], plate[clear], rtol=2e-3).all(axis=-1)
            assert exact.mean() > 0.999, exact.mean()
    assert edges[0.15] > 3 * edges[0.0]


def _plate_file(tmp_path, colour) -> str:
    path = tmp_path / f"plate-{'-'.join(map(str, colour))}.exr"
    pixels = np.broadcast_to(np.array(colour, np.float32), (HEIGHT, WIDTH, 3))
    assert oiio.ImageBuf(np.ascontiguousarray(pixels)).write(str(path))
    return str(path)


@pytest.mark.parametrize(("colour", "channel"), [((0.6, 0.08, 0.05), 0), ((0.04, 0.1, 0.6), 2)])
def test_light_from_the_plate_tints_the_rims_with_the_plate(tmp_path, variant, colour, channel):
    data = _scene(
        tmp_path,
        render={"background": _plate_file(tmp_path, colour), "environment": {"image": "plate"}},
    )
    image = _render(data, variant)
    rim = image["A"] > 0.99
    element = np.stack([image[c][rim] for c in "RGB"], axis=-1)
    # what the bubble shows (plate through it, rims lit by the plate's light) is the plate's hue
    seen = element + (1 - image["A"][rim])[:, None] * np.array(colour)
    mean = seen.mean(axis=0)
    assert mean[channel] > 2 * np.delete(mean, channel).max(), mean


def test_light_from_the_built_in_plate_stays_close_to_the_built_in_sky(tmp_path, variant):
    looks = {}
    for image in ("builtin:underwater", "plate"):
        data = _scene(tmp_path, render={"environment": {"image": image}, "spp": 32})
        data["output"]["directory"] = str(tmp_path / image.replace(":", "-"))
        rendered = _render(data, variant)
        covered = rendered["A"] > 0.99
        # medians: the built-in sky's sun glints, a few pixels a hundred times the water's
        # light, are daylight's and not the plate's
        looks[image] = np.array([np.median(rendered[c][covered]) for c in "RGB"])
    builtin, plate = looks["builtin:underwater"], looks["plate"]
    assert np.abs(plate - builtin).max() < 0.35 * builtin.max(), (builtin, plate)
    assert np.argmax(plate) == np.argmax(builtin)


def test_plate_framing_picks_the_part_of_a_portrait_plate(tmp_path):
    rows, cols = 300, 100
    portrait = np.zeros((rows, cols, 3), np.float32)
    portrait[..., 1] = np.linspace(1, 0, rows)[:, None]  # green fades from top to bottom
    path = tmp_path / "portrait.exr"
    assert oiio.ImageBuf(portrait).write(str(path))
    top = load_plate(path, 40, 20, offset=(0, 1))[0]
    middle = load_plate(path, 40, 20)[0]
    bottom = load_plate(path, 40, 20, offset=(0, -1))[0]
    zoomed = load_plate(path, 40, 20, scale=2)[0]
    # the crop is the full width, 50 rows of 300: at the top, centred, at the bottom
    assert top[0, 0, 1] > 0.97 and top[-1, 0, 1] > 0.8
    assert abs(middle[10, 0, 1] - 0.5) < 0.02
    assert bottom[-1, 0, 1] < 0.03 and bottom[0, 0, 1] < 0.2
    span = lambda image: image[0, 0, 1] - image[-1, 0, 1]  # noqa: E731
    assert abs(span(zoomed) - span(middle) / 2) < 0.01


def test_plate_framing_refuses_an_offset_outside_the_plate(tmp_path):
    from pydantic import ValidationError

    data = _scene(tmp_path, render={"background_framing": {"offset": [0, 1.5]}})
    with pytest.raises(ValidationError, match="less than or equal to 1"):
        Scene.model_validate(data)
    data = _scene(tmp_path, render={"background_framing": {"scale": 0.5}})
    with pytest.raises(ValidationError, match="greater than or equal to 1"):
        Scene.model_validate(data)


def test_fit_to_view_crops_a_wide_plate_to_the_view_aspect():
    wide = np.zeros((10, 40, 3), np.float32)
    wide[:, :, 0] = np.arange(40)[None, :]
    assert fit_to_view(wide, 10, 10, offset=(1, 0))[0, 0, 0] == 30.0
    assert fit_to_view(wide, 10, 10)[0, 0, 0] == 15.0


@pytest.mark.parametrize(
    ("mode", "distance", "metres", "shutter"),
    [("paper", 6.0, 0.01, 0.0), ("realistic", 0.5, 1.0, 0.5)],
)
def test_defaults_follow_the_mode_and_give_way_to_the_scene(
    tmp_path, mode, distance, metres, shutter
):
    scene = Scene.model_validate(_scene(tmp_path, mode))
    assert (scene.background_distance, scene.metres_per_unit, scene.shutter) == (
        distance,
        metres,
        shutter,
    )
    given = _scene(
        tmp_path,
        mode,
        render={
            "background_distance": 2.0,
            "water": {"metres_per_unit": 0.3},
            "motion_blur": {"shutter": 0.25},
        },
    )
    scene = Scene.model_validate(given)
    assert (scene.background_distance, scene.metres_per_unit, scene.shutter) == (2.0, 0.3, 0.25)


KERNELS_PER_FRAME = """
import json, sys
import drjit as dr
from bubble_render.pipeline import run
from bubble_render.scene import Scene

scene = Scene.model_validate(json.loads(sys.argv[1]))
dr.set_flag(dr.JitFlag.KernelHistory, True)
built = []
for _ in run(scene, list(range(1, scene.frames.count + 1)), "all", "llvm_ad_rgb"):
    history = dr.kernel_history()
    built.append(sum(k["type"] == dr.KernelType.JIT and not k.get("cache_hit") for k in history))
print(json.dumps(built))
"""


def test_a_blurred_sequence_with_a_merge_compiles_its_kernels_once(tmp_path):
    import json
    import subprocess
    import sys

    from conftest import _skip_reason

    if _skip_reason("llvm_ad_rgb"):
        pytest.skip(_skip_reason("llvm_ad_rgb"))
    data = _scene(
        tmp_path,
        frames={"count": 6},
        render={"motion_blur": {"shutter": 0.5, "steps": 4}, "spp": 4},
    )
    # two touching bubbles merge into one: the bubble mesh shrinks, the states move it
    data["bubbles"]["placed"] = [
        {"center": [-0.5, 0.0], "radius": 0.5},
        {"center": [0.5, 0.0], "radius": 0.5},
    ]
    # a process of its own, as a sequence renders: nothing another test left pending is fused
    # into its first kernel, and an empty kernel cache compiles everything it needs
    environment = {**os.environ, "DRJIT_CACHE_DIR": str(tmp_path / "kernels")}
    finished = subprocess.run(
        [sys.executable, "-c", KERNELS_PER_FRAME, json.dumps(data)],
        capture_output=True,
        text=True,
        env=environment,
        check=True,
    )
    built = json.loads(finished.stdout.splitlines()[-1])
    assert built[0] >= 1 and built[1:] == [0] * 5, built
