"""Rendering only where the bubbles are: the footprint, the pixel tracer, its samples, adaptive
sampling, against full-frame renders and Mitsuba's own path tracer."""

from __future__ import annotations

import numpy as np
import pytest

from bubble_render.render.camera import camera_at
from bubble_render.render.footprint import (
    Footprint,
    Pinhole,
    bubble_rectangles,
    footprint_pixels,
    merged_rectangles,
)
from bubble_render.render.plate import underwater_plate
from bubble_render.render.sequence import SequenceRenderer
from bubble_render.scene_file import load_scene, with_overrides
from bubble_render.sim import simulate
from bubble_render.sim.mesh import build_meshes

CAMERA = Pinhole(
    position=np.array([0.0, 0.0, 10.0]),
    forward=np.array([0.0, 0.0, -1.0]),
    up=np.array([0.0, 1.0, 0.0]),
    tangent=np.tan(np.radians(20.0)),
    width=160,
    height=90,
)


def test_a_box_in_view_projects_where_a_pinhole_puts_its_corners():
    # a unit cube at the target: its front face (depth 9.5) is the widest, 1 / (9.5 tan 20)
    # of the half-width across: 80 px * 1 / (9.5 * 0.364) = 23.1 px either side of the centre
    rectangle = bubble_rectangles(np.array([[-0.5] * 3]), np.array([[0.5] * 3]), CAMERA)[0]
    half = 80 / (9.5 * np.tan(np.radians(20.0))) * 0.5
    assert rectangle.tolist() == [
        int(np.floor(80 - half)) - 1,
        int(np.floor(45 - half)) - 1,
        int(np.ceil(80 + half)) + 1,
        int(np.ceil(45 + half)) + 1,
    ]


def test_boxes_behind_the_camera_take_the_frame_and_boxes_outside_it_nothing():
    lows = np.array([[-1.0, -1.0, 9.0], [100.0, 0.0, 0.0]])
    highs = np.array([[1.0, 1.0, 11.0], [101.0, 1.0, 1.0]])
    behind, outside = bubble_rectangles(lows, highs, CAMERA)
    assert behind.tolist() == [0, 0, 160, 90]
    assert outside[0] >= outside[2]  # empty
    assert not len(footprint_pixels(Footprint(np.array([outside])), CAMERA))


def test_a_thin_lens_widens_a_box_out_of_focus_and_not_one_in_focus():
    lows, highs = np.array([[-0.1, -0.1, -0.1]]), np.array([[0.1, 0.1, 0.1]])
    pinhole = bubble_rectangles(lows, highs, CAMERA)[0]
    lens = dict(CAMERA.__dict__, aperture=0.5)
    in_focus = bubble_rectangles(lows, highs, Pinhole(**{**lens, "focus_distance": 10.0}))[0]
    out_of_focus = bubble_rectangles(lows, highs, Pinhole(**{**lens, "focus_distance": 3.0}))[0]
    width = lambda r: r[2] - r[0]  # noqa: E731
    # |1/z - 1/f| * aperture in tangent units: at z 9.9, f 10 about 0.0005 (0.1 px); f 3: 0.116
    assert width(in_focus) - width(pinhole) <= 2
    assert width(out_of_focus) - width(pinhole) >= 2 * 0.116 * 80 / np.tan(np.radians(20)) - 2


def test_merged_rectangles_cover_their_inputs_and_do_not_overlap():
    rng = np.random.default_rng(3)
    corners = rng.integers(0, 150, (40, 2))
    rectangles = np.hstack([corners, corners + rng.integers(1, 30, (40, 2))])
    merged = merged_rectangles(rectangles)
    covered = np.zeros((200, 200), dtype=int)
    for c0, r0, c1, r1 in merged:
        covered[r0:r1, c0:c1] += 1
    assert covered.max() == 1
    square = Pinhole(**{**CAMERA.__dict__, "width": 200, "height": 200})
    assert (covered.ravel()[footprint_pixels(Footprint(rectangles), square)] == 1).all()


@pytest.mark.parametrize(
    ("fov", "aperture", "focus_distance"), [(40, 0.0, 1.0), (40, 0.3, 6.0), (120, 0.0, 1.0)]
)
def test_a_sphere_footprint_holds_every_pixel_a_ray_of_which_meets_the_sphere(
    fov, aperture, focus_distance
):
    """Rays through 6 x 6 points of every pixel (and, with a lens, 16 points of it) against
    three spheres, one of them near the frame's edge: each pixel that one of them meets is in
    the footprint, which leaves out most of the rectangles' corners (a wide view too, where
    angles and film distances differ most)."""
    tangent = np.tan(np.radians(fov / 2))
    optics = {"aperture": aperture, "focus_distance": focus_distance, "tangent": tangent}
    camera = Pinhole(**{**CAMERA.__dict__, **optics})
    centers = np.array([[0.3, 0.2, 0.0], [-2.9, 1.2, 2.0], [1.0, -0.8, -3.0]])
    radii = np.array([0.8, 0.4, 1.5])
    footprint = Footprint(
        bubble_rectangles(centers - radii[:, None], centers + radii[:, None], camera),
        (centers, radii),
    )
    traced = np.zeros(camera.width * camera.height, dtype=bool)
    traced[footprint_pixels(footprint, camera)] = True
    right, upward, forward = camera.axes()
    within = (np.arange(6) + 0.5) / 6
    columns = (np.arange(camera.width)[:, None] + within).ravel()
    rows = (np.arange(camera.height)[:, None] + within).ravel()
    x = (columns - camera.width / 2) / camera.pixels_per_tangent
    y = (camera.height / 2 - rows) / camera.pixels_per_tangent
    lens = (
        [(0.0, 0.0)]
        if aperture == 0
        else [
            (np.cos(a) * r, np.sin(a) * r)
            for a in np.linspace(0, 2 * np.pi, 8, endpoint=False)
            for r in (0.5, 1.0)
        ]
    )
    met = np.zeros((camera.height, camera.width), dtype=bool)
    for u, v in lens:
        origin = camera.position + aperture * (u * right + v * upward)
        focus = camera.position + (focus_distance if aperture else 1.0) * (
            forward + x[None, :, None] * right + y[:, None, None] * upward
        )
        direction = focus - origin
        direction /= np.linalg.norm(direction, axis=-1, keepdims=True)
        for center, radius in zip(centers, radii, strict=True):
            to_center = center - origin
            along = direction @ to_center
            miss = np.sum(to_center**2) - along**2
            hits = (miss <= radius**2) & (along > 0)
            met |= hits.reshape(camera.height, 6, camera.width, 6).any(axis=(1, 3))
    assert met.sum() > 100
    assert traced[met.ravel()].all()
    in_rectangles = footprint_pixels(Footprint(footprint.rectangles), camera)
    assert traced.sum() < 0.85 * len(in_rectangles)


def _default_frame(variant, frame=26, **overrides):
    """A SequenceRenderer of the default scene, small, and the meshes of one of its frames."""
    scene = load_scene("scenes/default.yaml")
    scene = with_overrides(scene, {"render.resolution": [160, 90], "render.spp": 16, **overrides})
    states = simulate.frames(scene, np.random.default_rng(scene.seed))
    bubbles = next(state for number, state in states if number == frame)
    plate = underwater_plate(160, 90)
    sky = np.full((16, 32, 3), 0.5, dtype=np.float32)
    renderer = SequenceRenderer(scene, camera_at(scene), plate, sky, variant)
    return renderer, build_meshes(bubbles, 45, 36), plate


def _everywhere(renderer):
    """The renderer made to trace every pixel, whatever its bubbles."""
    whole = Footprint(np.array([[0, 0, *renderer.settings.resolution]]))
    renderer.footprint = lambda offsets=None, motion=None: whole
    return renderer


def test_a_footprint_frame_equals_the_full_frame_and_is_the_plate_outside(variant):
    renderer, meshes, plate = _default_frame(variant)
    masked = renderer.render(meshes, seed=11)
    full = _everywhere(_default_frame(variant)[0]).render(meshes, seed=11)
    # (scalar: Mitsuba's module serves the variant set last, which both renderers share)
    assert 0.03 < masked.traced < 0.5
    # outside the footprint: the plate exactly, and no camera ray of the full frame saw a bubble
    # there (the scalar coverage is 1 minus a white plate's brightness: rounding leaves ~1e-7)
    outside = masked.samples == 0
    np.testing.assert_array_equal(masked.beauty[outside], plate[outside])
    assert (full.coverage[outside] < 1e-4).all()
    if variant == "llvm_ad_rgb":
        # each pixel's samples depend on the seed and the pixel only: the same frame, bit for bit
        np.testing.assert_array_equal(masked.image, full.image)
    else:
        # scalar: Mitsuba's own samplers number a crop's pixels afresh; equal within the noise
        inside = full.coverage > 0
        difference = np.abs(masked.beauty - full.beauty)[inside]
        assert difference.mean() < 0.03


def _whole(renderer):
    """One Mitsuba scene of the JIT renderer's two (the backdrop's and the bubbles'), as
    Mitsuba's own integrators need it."""
    import mitsuba as mi

    shapes = [*renderer.scene.shapes(), *renderer.bubbles.shapes()]
    description = {"type": "scene", "sensor": renderer.scene.sensors()[0]}
    description.update({f"shape_{index}": shape for index, shape in enumerate(shapes)})
    if renderer.scene.environment() is not None:
        description["environment"] = renderer.scene.environment()
    return mi.load_dict(description)


def test_the_tracer_agrees_with_mitsubas_path_tracer(jit_variant):
    import mitsuba as mi

    renderer, meshes, _ = _default_frame(jit_variant, **{"render.spp": 256})
    ours = renderer.render(meshes, seed=3)
    path = mi.load_dict({"type": "path", "max_depth": renderer.settings.max_depth})
    theirs = np.array(mi.render(_whole(renderer), integrator=path, spp=256, seed=99))[..., :3]
    bubbles = ours.coverage > 0.99
    difference = (ours.beauty - theirs)[bubbles]
    # unbiased: the mean over ~900 bubble pixels within a few standard errors of 0; each
    # pixel within the noise of two 256-spp estimates (seed-to-seed RMSE about 0.02 here)
    assert bubbles.sum() > 500
    assert np.abs(difference.mean(axis=0)).max() < 0.005
    assert np.sqrt(np.mean(difference**2)) < 0.04


def test_water_in_the_tracer_matches_mitsubas_volumetric_path_tracer(jit_variant):
    overrides = {"render.water.absorption": True, "render.water.metres_per_unit": 0.5}
    overrides["render.spp"] = 64
    # one variant at a time: Mitsuba's module serves the variant set last
    jit, meshes, _ = _default_frame(jit_variant, **overrides)
    ours = jit.render(meshes, seed=5)
    dry = _default_frame(jit_variant, **{"render.spp": 64})[0].render(meshes, seed=5)
    theirs = _default_frame("scalar_rgb", **overrides)[0].render(meshes, seed=5)
    bubbles = (ours.coverage > 0.99) & (theirs.coverage > 0.99)
    tint = dry.beauty[bubbles].mean(axis=0) - ours.beauty[bubbles].mean(axis=0)
    difference = (ours.beauty - theirs.beauty)[bubbles].mean(axis=0)
    # the water darkens the bubbles measurably, and both estimators agree on how much
    assert tint.max() > 0.02
    assert np.abs(difference).max() < 0.2 * tint.max()


def test_adaptive_sampling_spends_samples_unevenly_and_re_renders_identically(jit_variant):
    renderer, meshes, _ = _default_frame(jit_variant, **{"render.spp": 512, "render.noise": 0.05})
    first = renderer.render(meshes, seed=8)
    again = renderer.render(meshes, seed=8)
    np.testing.assert_array_equal(first.image, again.image)
    traced = first.samples > 0
    # at least two rounds of 32 everywhere; the noisy rims take more, the flat plate no more
    assert first.samples[traced].min() == 64
    assert first.samples.max() > 64
    assert np.median(first.samples[traced]) < 512


def test_a_loose_noise_target_stops_every_pixel_after_two_rounds_whatever_the_cap(jit_variant):
    loose = {"render.noise": 1.0}
    capped, meshes, _ = _default_frame(jit_variant, **loose, **{"render.spp": 64})
    generous, _, _ = _default_frame(jit_variant, **loose, **{"render.spp": 1024})
    np.testing.assert_array_equal(
        capped.render(meshes, seed=2).image, generous.render(meshes, seed=2).image
    )


def test_new_footprints_build_no_new_kernels(jit_variant):
    import drjit as dr

    renderer, meshes, _ = _default_frame(jit_variant)
    shifts = [[2.0, 0.0, 0.0], [0.0, 1.5, 0.0], [-3.0, -1.0, 2.0], [1.0, -1.0, 0.0]]
    shifts += [[-1.5, 0.5, 0.0], [0.5, 1.0, -1.0]]
    dr.set_flag(dr.JitFlag.KernelHistory, True)
    try:
        dr.kernel_history()  # clear
        per_frame = []
        for seed, shift in enumerate(shifts):
            moved = [
                type(mesh)(
                    mesh.bubble_id, mesh.vertices + np.float32(shift), mesh.faces, mesh.normals
                )
                for mesh in meshes
            ]
            frame = renderer.render(moved, seed=seed)
            per_frame.append(_tracer_kernels(dr))
            assert 0 < frame.traced < 0.5
    finally:
        dr.set_flag(dr.JitFlag.KernelHistory, False)
    # one tracer kernel for every footprint (an unaligned pixel list would make a second)
    assert len(set().union(*per_frame)) == 1


def _tracer_kernels(dr) -> set[str]:
    """Hashes of the large JIT kernels launched since the last call: the path tracer's (the
    small ones, Mitsuba's own geometry updates, come and go with what a frame changes)."""
    return {
        kernel["hash"]
        for kernel in dr.kernel_history()
        if kernel["type"] == dr.KernelType.JIT and kernel["operation_count"] > 500
    }


@pytest.mark.parametrize("kind", ["independent", "multijitter"])
def test_each_pixel_has_its_own_stream_whatever_else_is_traced(kind, jit_variant):
    import drjit as dr
    import mitsuba as mi

    from bubble_render.render import variant as variants
    from bubble_render.render.samples import PixelSamples

    variants.set_variant(jit_variant)
    alone = PixelSamples.seeded(kind, mi.UInt32([7]), mi.UInt32(4), 16)
    among = PixelSamples.seeded(kind, mi.UInt32([3, 7, 9]), mi.UInt32(4), 16)
    first, second = alone.next_2d(), among.next_2d()
    dr.eval(first, second)
    assert (first.x[0], first.y[0]) == (second.x[1], second.y[1])
    assert second.x[0] != second.x[1]


def test_multijittered_samples_fill_every_stratum_once_per_round(jit_variant):
    import mitsuba as mi

    from bubble_render.render import variant as variants
    from bubble_render.render.samples import PixelSamples

    variants.set_variant(jit_variant)
    count = 12
    samples = PixelSamples.seeded("multijitter", mi.UInt32([5]), mi.UInt32(9), count)
    rounds = []
    for _ in range(2 * count):
        line, point = samples.next_1d(), samples.next_2d()
        rounds.append((line[0], point.x[0], point.y[0]))
        samples.advance()
    values = np.array(rounds)
    for start in (0, count):  # each round: one sample in each of the 12 strata of each axis
        strata = np.floor(values[start : start + count] * count).astype(int)
        for axis in range(3):
            assert sorted(strata[:, axis]) == list(range(count))
        # 2D: one per cell of the 3 x 4 grid too
        cells = {(x * 3 // 1, y * 4 // 1) for x, y in values[start : start + count, 1:]}
        assert len(cells) == count
    assert not np.allclose(values[:count], values[count:])  # a new shuffle each round


def test_the_kernel_ranks_a_pixels_bubbles_as_cryptomatte_does(jit_variant, rng):
    """A pixel's (slot, count) pairs leave the kernel in `cryptomatte.ranked`'s order: most
    counted first, equal counts by slot, empty pairs last; with ties, and with more bubbles
    than a pixel keeps."""
    import mitsuba as mi

    from bubble_render.render import variant as variants
    from bubble_render.render.cryptomatte import ranked
    from bubble_render.render.integrator import SLOTS, _by_coverage, _counted

    variants.set_variant(jit_variant)
    samples, lanes = 16, 3000
    met = rng.integers(0, 7, size=(samples, lanes)).astype(np.float32)
    met[:, :300] = 0  # no bubble
    met[:, 300:600] = np.where(np.arange(samples)[:, None] % 2, 3, 5)  # a tie
    slots = tuple((mi.Float(0.0), mi.Float(0.0)) for _ in range(SLOTS))
    for sample in met:
        slots = _counted(slots, mi.Float(sample))

    def arrays(pairs):
        return (
            np.stack([np.asarray(slot) for slot, _ in pairs], axis=1).astype(np.int64),
            np.stack([np.asarray(count) / samples for _, count in pairs], axis=1),
        )

    kernel_slots, kernel_coverage = arrays(_by_coverage(slots))
    expected_slots, expected_coverage = ranked(*arrays(slots), SLOTS)
    assert len(np.unique(met[:, 600:].T, axis=0)) > 1000  # many kinds of pixel
    np.testing.assert_array_equal(kernel_slots, expected_slots)
    np.testing.assert_array_equal(kernel_coverage.astype(np.float32), expected_coverage)


@pytest.mark.parametrize("centre_z", [-0.5, 0.0, 0.8])
def test_a_sphere_reaching_the_cameras_plane_keeps_every_pixel_of_its_rectangle(centre_z):
    """A bubble's bounding sphere that reaches the plane of the camera (here one holding the
    camera itself, in front of, level with or behind it) is seen, in part, from every pixel of
    its rectangle: none may be dropped by the sphere test, which holds for spheres wholly in
    front only."""
    camera = Pinhole(
        np.zeros(3), np.array([0.0, 0.0, -1.0]), np.array([0.0, 1.0, 0.0]), 1.0, 120, 120
    )
    centre, radius = np.array([[0.0, 0.0, centre_z]]), np.array([1.0])
    lows, highs = centre - radius[:, None], centre + radius[:, None]
    rectangles = bubble_rectangles(lows, highs, camera)
    assert rectangles.tolist() == [[0, 0, 120, 120]]  # a box reaching behind: the whole image
    pixels = footprint_pixels(Footprint(rectangles, (centre, radius)), camera)
    np.testing.assert_array_equal(pixels, np.arange(120 * 120))
