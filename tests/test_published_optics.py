"""How an air bubble in water looks, against published optics rather than the package's numbers.

Sources (``shared/notes/physics-and-optics.md``): the indices of air 1.00028 and water 1.3330
(Mitsuba's ``'air'`` and ``'water'``), a relative index of 0.75 and a critical angle of 48.6
degrees; Fresnel reflectance of about 2% at normal incidence; a bubble is a diverging lens that
shows the background upright and shrunk; pure water absorbs 0.34 / 0.0325 / 0.0114 per metre at
650 / 510 / 475 nm (Pope and Fry 1997). Every expected value is one of these figures, or follows
from them by Snell's law and Fresnel's equations written out here.
"""

from __future__ import annotations

import numpy as np
import OpenImageIO as oiio
import pytest
from conftest import scene_file
from published import N_AIR, N_WATER, refract

from bubble_render.output import frame_paths
from bubble_render.pipeline import run
from bubble_render.render import plate, water
from bubble_render.render.images import read_exr
from bubble_render.scene import Scene
from bubble_render.scene_file import load_scene

#: Fresnel reflectance at normal incidence, air against water: about 2%
NORMAL_REFLECTANCE = ((N_WATER - N_AIR) / (N_WATER + N_AIR)) ** 2


def test_the_snell_window_is_waters_critical_angle():
    """Light from above the surface reaches the water within the critical angle, 48.6 degrees."""
    critical = np.degrees(np.arcsin(N_AIR / N_WATER))
    window = plate.SNELL_WINDOW_DEGREES
    assert window == pytest.approx(critical, abs=0.05)


def test_water_absorbs_what_pope_and_fry_measured():
    """0.34 / 0.0325 / 0.0114 per metre at 650 / 510 / 475 nm (Pope and Fry 1997), per scene
    unit as many metres as a unit holds."""
    assert water.POPE_FRY == (0.34, 0.0325, 0.0114)
    data = {
        "version": 1,
        "bubbles": {"placed": [{"center": [0.0, 0.0], "radius": 0.5}]},
        "render": {"water": {"absorption": True, "metres_per_unit": 0.05}},
    }
    sigma = water.water_sigma(Scene.model_validate(data))
    np.testing.assert_allclose(sigma, 0.05 * np.array([0.34, 0.0325, 0.0114]), rtol=1e-12)


# ---------------------------------------------------------------- rendered


SIZE, RADIUS = 96, 1.4  # one bubble of radius 1.4 at the origin, seen from z = 8, fov 40


def _one_bubble_over(tmp_path, pixels: np.ndarray, variant: str) -> dict[str, np.ndarray]:
    """The EXR channels of one bubble over the plate `pixels`, lit by nothing but the plate."""
    assert oiio.ImageBuf(np.ascontiguousarray(pixels, dtype=np.float32)).write(
        str(tmp_path / "plate.exr")
    )
    changes = {
        "render.resolution": [SIZE, SIZE],
        "render.spp": 64,
        "render.background": "plate.exr",
        "render.environment": {"intensity": 0},
        "bubbles.placed": [{"center": [0.0, 0.0], "radius": RADIUS}],
    }
    scene = load_scene(scene_file(tmp_path, changes=changes))
    assert scene.background_distance == 6.0 and scene.render.camera.fov == 40.0
    list(run(scene, [1], "all", variant))
    return read_exr(frame_paths(scene, 1)["exr"])[1]


def _impact(alpha: np.ndarray) -> np.ndarray:
    """Each pixel's distance from the bubble's centre, in bubble radii seen on screen."""
    rows, cols = np.indices(alpha.shape)
    covered = alpha > 0.99
    radius = np.sqrt(covered.sum() / np.pi)
    return np.hypot(rows - rows[covered].mean(), cols - cols[covered].mean()) / radius


def test_the_centre_of_a_bubble_passes_the_plate_less_two_fresnel_reflections(tmp_path, variant):
    """Through its centre the bubble shows a uniform plate dimmed by two surfaces met head on,
    ``(1 - R)^2`` with R about 2%: 0.96. 0.01: 64 samples over 70 pixels leave 0.002 of noise,
    and R varies by under 0.1% out to 0.2 radii; the band allows R from about 1.5% to 2.5%."""
    channels = _one_bubble_over(tmp_path, np.full((SIZE, SIZE, 3), 0.8), variant)
    central = (channels["A"] > 0.99) & (_impact(channels["A"]) < 0.2)
    seen = np.mean([channels[c][central].mean() for c in "RGB"]) / 0.8
    assert seen == pytest.approx((1 - NORMAL_REFLECTANCE) ** 2, abs=0.01)


def _plate_x(theta: float, camera: float, behind: float) -> float:
    """Where on the plate plane (``behind`` the bubble's centre) a ray leaving the camera (at
    ``camera`` in front of it) at angle `theta` lands, through the sphere of RADIUS: Snell's law
    at both surfaces, in the plane of the ray and the axis."""
    origin = np.array([0.0, camera])
    direction = np.array([np.sin(theta), -np.cos(theta)])
    along = -(origin @ direction) - np.sqrt((origin @ direction) ** 2 - origin @ origin + RADIUS**2)
    entry = origin + along * direction
    inside = refract(direction, entry / RADIUS, N_WATER / N_AIR)
    exit_ = entry + (-2 * (entry @ inside)) * inside
    out = refract(inside, -exit_ / RADIUS, N_AIR / N_WATER)
    return float(exit_[0] + (-behind - exit_[1]) / out[1] * out[0])


def test_reference_ray_trace_is_the_paraxial_ball_lens_near_the_axis():
    """Checks this file's reference trace `_plate_x`, not the package: close to the axis it
    lands where a thin lens at the bubble's centre puts the plate, of the ball lens's focal
    length ``n R / (2 (n - 1))`` = -1.5 R for the relative index n = 0.75 (a ball lens's
    principal planes pass through its centre). A ray a milliradian off the axis crosses the
    bubble 0.006 R from it, where the spherical aberration is of order 0.006^2: 1e-4 bounds it."""
    camera, behind, angle = 8.0, 6.0, 1e-3
    relative = N_AIR / N_WATER
    focal = relative * RADIUS / (2 * (relative - 1))
    image = 1 / (1 / focal - 1 / behind)  # negative: a virtual image, on the plate's side
    magnification = -image / behind
    paraxial = (camera - image) / magnification * np.tan(angle)
    assert _plate_x(angle, camera, behind) == pytest.approx(paraxial, rel=1e-4)


def test_through_the_bubble_the_plate_shrinks_as_snells_law_says(tmp_path, variant):
    """A bubble is a diverging lens: across its centre a left-to-right ramp on the plate climbs
    faster per pixel than it does on the plate itself, by the factor Snell's law gives for
    this view (2.66; a paraxial ball lens of focal length -1.5 R gives 2.63), and the ramp
    climbs the same way (upright). Measured as a line fitted over the central 0.35 radii,
    against the same fit to the traced ramp dimmed by ``(1 - R)^2``. 4%: the texels' steps
    (a texel spans 1/95 of the ramp), noise, and the faceted mesh; a relative index of 0.7 or
    0.8 instead of 0.75 would change the factor by 15-20%."""
    ramp = np.broadcast_to(np.linspace(0, 1, SIZE)[None, :, None], (SIZE, SIZE, 3))
    channels = _one_bubble_over(tmp_path, ramp, variant)
    camera, behind, tangent = 8.0, 6.0, np.tan(np.radians(20.0))
    half_width = (camera + behind) * tangent  # the plate fills the view
    cols = np.arange(SIZE)
    angles = np.arctan((cols + 0.5 - SIZE / 2) / (SIZE / 2) * tangent)
    pixel_radius = RADIUS / camera / tangent * SIZE / 2
    central = np.abs(cols + 0.5 - SIZE / 2) < 0.35 * pixel_radius
    landed = np.array([_plate_x(a, camera, behind) for a in angles[central]])
    texel = (landed + half_width) / (2 * half_width) * SIZE - 0.5  # texel j holds j / (SIZE - 1)
    expected = (1 - NORMAL_REFLECTANCE) ** 2 * texel / (SIZE - 1)
    seen = channels["R"][SIZE // 2 - 1 : SIZE // 2 + 1, central].mean(axis=0)
    slope, expected_slope = (
        np.polyfit(cols[central], seen, 1)[0],
        np.polyfit(cols[central], expected, 1)[0],
    )
    assert slope == pytest.approx(expected_slope, rel=0.04)
