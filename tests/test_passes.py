"""The compositing passes, read back from the EXR with OpenImageIO and checked against what the
simulation and the meshes say: refraction STMap with reflect/transmit, Cryptomatte, motion
vectors, element depth, the data window, the colour space; and the USD cache, read with pxr."""

from __future__ import annotations

import itertools
import json
import struct
from pathlib import Path

import mmh3
import numpy as np
import OpenImageIO as oiio
import pytest
import shapely
from published import N_AIR, N_WATER
from scipy.ndimage import map_coordinates

from bubble_render.output import frame_paths, usd_path
from bubble_render.pipeline import run
from bubble_render.render.images import (
    linear_to_srgb,
    over,
    read_exr,
    read_image,
    srgb_to_linear,
)
from bubble_render.render.passes import replated
from bubble_render.render.plate import fit_to_view
from bubble_render.scene_file import load_scene, with_overrides
from bubble_render.sim import simulate
from bubble_render.sim.mesh import build_meshes

SCENE = """\
version: 1
seed: 5
frames: {count: 4, fps: 24}
bubbles:
  placed:
    - {center: [-0.8, 0.0], radius: 0.6}
    - {center: [0.9, 0.1], radius: 0.5}
render:
  resolution: [96, 60]
  spp: 64
  max_depth: 12
  camera: {fov: 40, position: [0, 0, 8], target: [0, 0, 0]}
output:
  directory: OUT
"""
FRONT = {"fov": 40, "position": [0, 0, 8], "target": [0, 0, 0]}
#: from the side, the two bubbles overlap on screen, the second one nearer
SIDE = {"fov": 30, "position": [8, 0.5, 2.5], "target": [0, 0, 0]}


def _write_plate(path, pixels):
    assert oiio.ImageBuf(np.ascontiguousarray(pixels, dtype=np.float32)).write(str(path))
    return path


def _smooth_plate(width, height, tilt):
    rows, columns = np.mgrid[0:height, 0:width] / np.array([height, width])[:, None, None]
    return np.dstack([0.2 + 0.6 * columns, 0.3 + tilt * rows, 0.6 - 0.4 * columns * rows]).astype(
        np.float32
    )


def _textured_plate(width, height):
    rows, columns = np.mgrid[0:height, 0:width]
    stripes = 0.5 + 0.4 * np.sin(columns / 3.0) * np.cos(rows / 5.0)
    return np.dstack([stripes, 0.7 * stripes + 0.1, 0.3 + 0.2 * stripes]).astype(np.float32)


def _render(write_scene, tmp_path, variant, name, plate, camera=FRONT, changes=None, frame=2):
    """`frame` of `SCENE` over `plate` from `camera`, with `changes` (`conftest.changed`)."""
    plate_path = _write_plate(tmp_path / f"{name}.exr", plate)
    changes = {
        "render.camera": camera,
        "render.background": str(plate_path),
        "output.directory": str(tmp_path / name),
        **(changes or {}),
    }
    scene = load_scene(write_scene(SCENE, f"{name}.yaml", changes))
    list(run(scene, [frame], "all", variant))
    return scene


def _stmap_lookup(plate, stmap_u, stmap_v):
    """Nuke's STMap node: `plate` looked up at (u, v), 0-1 across it, v up, bilinear."""
    height, width, _ = plate.shape
    x, y = stmap_u * width - 0.5, (1.0 - stmap_v) * height - 0.5
    return np.dstack(
        [map_coordinates(plate[..., c], [y, x], order=1, mode="nearest") for c in range(3)]
    )


def _psnr(estimate, truth):
    return 10 * np.log10(1.0 / np.mean((estimate - truth) ** 2))


def test_reflect_plus_transmit_times_the_stmap_rebuilds_the_bubbles_over_a_new_plate(
    write_scene, tmp_path, variant
):
    width, height = 96, 60
    first, second = _textured_plate(width, height), _smooth_plate(width, height, 0.5)
    rendered = _render(write_scene, tmp_path, variant, "first", first)
    again = _render(write_scene, tmp_path, variant, "second", second)
    _, passes = read_exr(frame_paths(rendered, 2)["exr"])
    _, truth = read_exr(frame_paths(again, 2)["exr"])
    alpha = passes["A"]
    covered = alpha > 0
    assert covered.sum() > 300

    def layer(channels, name):
        return np.dstack([channels[f"{name}.{c}" if name else c] for c in "RGB"])

    # the element over the second plate from the first render's passes alone, then composited
    transmitted = layer(passes, "transmit") * _stmap_lookup(
        second, passes["stmap.u"], passes["stmap.v"]
    )
    rebuilt = layer(passes, "reflect") + transmitted + (1 - alpha[..., None]) * second
    expected = layer(truth, "") + (1 - truth["A"][..., None]) * second
    assert _psnr(rebuilt[covered], expected[covered]) >= 30.0
    # what the plate gives: without it the bubbles are not rebuilt
    unlit = rebuilt - transmitted
    assert _psnr(unlit[covered], expected[covered]) < 25.0


#: a CC0 photograph (Rachel Michetti's, scikit-image's ``coffee``), 192x128
PHOTOGRAPH = Path(__file__).parent / "data" / "coffee.png"


def test_the_passes_rebuild_the_bubbles_over_a_photograph_by_the_readme_recipe(
    write_scene, tmp_path, jit_variant
):
    # a photograph's detail is what a pixel seen through a bubble averages over several plate
    # pixels of; the STMap keeps to the plate point most of a pixel's light comes from, and
    # the recipe's box filter (stmapblur.size) averages about it as the render did
    width, height = 96, 60
    photograph = fit_to_view(srgb_to_linear(read_image(PHOTOGRAPH)[0]), width, height)
    rendered = _render(write_scene, tmp_path, jit_variant, "first", _textured_plate(width, height))
    again = _render(write_scene, tmp_path, jit_variant, "second", photograph)
    _, passes = read_exr(frame_paths(rendered, 2)["exr"])
    _, truth = read_exr(frame_paths(again, 2)["exr"])
    alpha = passes["A"][..., None]
    covered = passes["A"] > 0
    assert covered.sum() > 300
    expected = np.dstack([truth[c] for c in "RGB"]) + (1 - truth["A"][..., None]) * photograph
    rebuilt = replated(passes, photograph) + (1 - alpha) * photograph
    assert _psnr(rebuilt[covered], expected[covered]) >= 30.0
    # what the photograph seen through the bubbles gives: without it they are not rebuilt
    reflected = np.dstack([passes[f"reflect.{c}"] for c in "RGB"])
    assert _psnr((reflected + (1 - alpha) * photograph)[covered], expected[covered]) < 25.0


def _axes(camera):
    """The camera's position, right, up and forward (up: y, as the scene's look-at has it)."""
    position = np.array(camera["position"], dtype=float)
    forward = np.array(camera["target"], dtype=float) - position
    forward /= np.linalg.norm(forward)
    right = np.cross(forward, [0.0, 1.0, 0.0])
    right /= np.linalg.norm(right)
    return position, right, np.cross(right, forward), forward


def _project(points, camera, width, height):
    """Film column and row (pixel centres at half-integers, rows down) of (..., 3) points."""
    position, right, up, forward = _axes(camera)
    relative = np.asarray(points, dtype=float) - position
    scale = width / (2 * np.tan(np.radians(camera["fov"]) / 2))
    depth = relative @ forward
    return width / 2 + relative @ right / depth * scale, height / 2 - relative @ up / depth * scale


def _meshes(scene, frame):
    """The frame's meshes as the run builds them."""
    states = simulate.frames(scene, np.random.default_rng(scene.seed))
    bubbles = next(state for number, state in states if number == frame)
    return build_meshes(bubbles, scene.mesh.profile_points, scene.mesh.segments)


def _refracted(direction, normal, eta):
    """Snell's law and Fresnel's for unit (n, 3) `direction` meeting unit `normal` (against
    it), relative index `eta` (from over to): the refracted unit direction (NaN where it is
    totally reflected) and the share of unpolarised light transmitted, (n,)."""
    incident = -np.sum(direction * normal, axis=-1, keepdims=True)
    with np.errstate(invalid="ignore"):
        refracted = np.sqrt(1.0 - eta**2 * (1.0 - incident**2))
        s = (eta * incident - refracted) / (eta * incident + refracted)
        p = (eta * refracted - incident) / (eta * refracted + incident)
        return eta * direction + (eta * incident - refracted) * normal, 1 - (s**2 + p**2)[:, 0] / 2


def _through_sphere(origin, direction, centre, radius):
    """Rays from `origin` along unit (n, 3) `direction` through an air sphere in water,
    refracted in and out: where they leave it, their direction then (NaN: no way through),
    and the share of their light that gets through, (n,)."""
    offset = origin - centre
    b = direction @ offset
    with np.errstate(invalid="ignore"):
        entry = origin + (-b - np.sqrt(b**2 - (offset @ offset - radius**2)))[:, None] * direction
    inside, entering = _refracted(direction, (entry - centre) / radius, N_WATER / N_AIR)
    # the chord from the entry point along the refracted ray
    exit_point = entry - 2 * np.sum(inside * (entry - centre), axis=-1, keepdims=True) * inside
    onward, leaving = _refracted(inside, (centre - exit_point) / radius, N_AIR / N_WATER)
    return exit_point, onward, entering * leaving


@pytest.mark.parametrize("roughness", [0.0, 0.05])
def test_the_stmap_points_where_snells_law_refracts_each_pixel_through_a_lone_bubble(
    write_scene, tmp_path, jit_variant, roughness
):
    # a lone bubble's straight-through refraction, traced by Snell's law through the sphere the
    # mesh is: the plate point each pixel's STMap names. Its internal reflections, a few per
    # cent of the light, arrive elsewhere and must not pull the coordinate off it, nor, on a
    # rough bubble, the light sampled from the plate
    width, height = 192, 120
    changes = {
        "bubbles.placed": [{"center": [0.0, 0.0], "radius": 0.8}],
        "render.resolution": [width, height],
        "render.background_distance": 6.0,
        "render.roughness": roughness,
    }
    plate = _smooth_plate(width, height, 0.3)
    scene = _render(write_scene, tmp_path, jit_variant, "lone", plate, changes=changes, frame=1)
    _, passes = read_exr(frame_paths(scene, 1)["exr"])
    (mesh,) = _meshes(scene, 1)
    centre = mesh.vertices.mean(axis=0)
    distances = np.linalg.norm(mesh.vertices - centre, axis=1)
    radius = distances.mean()
    assert np.ptp(distances) < 0.02 * radius  # a sphere, as the analytic trace takes it
    position, right, up, forward = _axes(FRONT)
    tangent = np.tan(np.radians(FRONT["fov"]) / 2)
    plate_depth = np.linalg.norm(np.array(FRONT["target"]) - position) + 6.0
    columns, rows = np.meshgrid(np.arange(width) + 0.5, np.arange(height) + 0.5)

    def plate_point(column, row):
        """The plate (u, v) that pixel positions' rays reach through the sphere, and their
        transmitted share of light."""
        x, y = (2 * column / width - 1) * tangent, (1 - 2 * row / height) * tangent * height / width
        direction = forward + x[..., None] * right + y[..., None] * up
        direction = (direction / np.linalg.norm(direction, axis=-1, keepdims=True)).reshape(-1, 3)
        leaving, onward, share = _through_sphere(position, direction, centre, radius)
        along = (plate_depth - (leaving - position) @ forward) / (onward @ forward)
        reached = leaving + along[:, None] * onward - position
        u = (reached @ right / (plate_depth * tangent) + 1) / 2
        v = (reached @ up / (plate_depth * tangent * height / width) + 1) / 2
        return u.reshape(column.shape), v.reshape(column.shape), share.reshape(column.shape)

    # each pixel's mean over an 8 x 8 grid of its rays, by their light, as the STMap weights
    # its samples; pixels whose rays all get through (none totally reflected at the rim) and
    # whose plate point is well inside the plate
    grid = (np.arange(8) + 0.5) / 8 - 0.5
    rays = [plate_point(columns + x, rows + y) for x in grid for y in grid]
    u, v, share = np.moveaxis(np.array(rays), 1, 0)
    through = np.all(np.isfinite(share), axis=0)
    with np.errstate(invalid="ignore"):
        u, v = (np.sum(coordinate * share, axis=0) / share.sum(axis=0) for coordinate in (u, v))
    chosen = through & (u > 0.1) & (u < 0.9) & (v > 0.1) & (v < 0.9) & (passes["A"] > 0.999)
    assert chosen.sum() > 400
    miss = np.hypot((passes["stmap.u"] - u) * width, (passes["stmap.v"] - v) * height)
    # the mesh's facets, strips between its meridians, bend rays a few tenths of a plate pixel
    # off the sphere's; a mean with the internal reflections' coordinates is pixels off, and
    # one with a rough surface's light samples on the plate (points the light picks, not the
    # path) tens of pixels. A rough surface spreads each pixel's refraction over a few plate
    # pixels about Snell's point, so that only its median holds to it
    assert np.median(miss[chosen]) < 0.5  # plate pixels
    if roughness == 0:
        assert miss[chosen].max() < 1.0


def _decoded(channels, header):
    """Per pixel the (id, coverage) ranks of the CryptoObject layers, ids as bubble names."""
    key = next(a.name.split("/")[1] for a in header.extra_attribs if a.name.endswith("/name"))
    assert header.get_string_attribute(f"cryptomatte/{key}/name") == "CryptoObject"
    assert header.get_string_attribute(f"cryptomatte/{key}/hash") == "MurmurHash3_32"
    assert header.get_string_attribute(f"cryptomatte/{key}/conversion") == "uint32_to_float32"
    manifest = json.loads(header.get_string_attribute(f"cryptomatte/{key}/manifest"))
    names = {struct.unpack(">f", bytes.fromhex(code))[0]: name for name, code in manifest.items()}
    ranks = []
    for layer in ("CryptoObject00", "CryptoObject01"):
        for first, second in ("RG", "BA"):
            ranks.append((channels[f"{layer}.{first}"], channels[f"{layer}.{second}"]))
    return names, ranks


def _hash_float(name):
    """The specification's own conversion of a name's MurmurHash3 to its float id."""
    bits = mmh3.hash(name, signed=False)
    exponent = min(max((bits >> 23) & 0xFF, 1), 254)
    return struct.unpack("<f", struct.pack("<I", (bits & 0x807FFFFF) | exponent << 23))[0]


def test_cryptomatte_ranks_match_the_meshes_projected_coverage_where_bubbles_overlap(
    write_scene, tmp_path, variant
):
    width, height = 96, 60
    scene = _render(write_scene, tmp_path, variant, "side", _smooth_plate(width, height, 0.3), SIDE)
    header, channels = read_exr(frame_paths(scene, 2)["exr"])
    names, ranks = _decoded(channels, header)
    assert set(names.values()) == {"bubble_0", "bubble_1"}
    assert all(_hash_float(name) == value for value, name in names.items())
    # the meshes' silhouettes on a 4 x 4 grid of points per pixel, the nearer bubble in front
    meshes = _meshes(scene, 2)
    grid = (np.arange(4) + 0.5) / 4
    columns = (np.arange(width)[:, None] + grid).ravel()
    rows = (np.arange(height)[:, None] + grid).ravel()
    points = np.stack(np.meshgrid(columns, rows), axis=-1)
    position = np.array(SIDE["position"])
    order = np.argsort([-np.linalg.norm(m.vertices.mean(axis=0) - position) for m in meshes])
    front = np.full(points.shape[:2], -1)
    for k in order:  # far to near: nearer bubbles overwrite
        column, row = _project(meshes[k].vertices[meshes[k].faces], SIDE, width, height)
        triangles = shapely.polygons(np.stack([column, row], axis=-1))
        silhouette = shapely.union_all(shapely.make_valid(triangles))
        inside = shapely.contains_xy(silhouette, points[..., 0], points[..., 1])
        front[inside] = meshes[k].bubble_id
    expected = {
        bubble_id: (front == bubble_id).reshape(height, 4, width, 4).mean(axis=(1, 3))
        for bubble_id in (0, 1)
    }
    # pixels where both show: the nearer bubble's rim over the farther one
    assert ((expected[0] > 0.1) & (expected[1] > 0.1)).sum() >= 10
    hidden = np.zeros((height, width), bool)
    decoded = {bubble_id: np.zeros((height, width)) for bubble_id in (0, 1)}
    for ids, coverage in ranks:
        for value, name in names.items():
            decoded[int(name.split("_")[1])] += np.where(ids == value, coverage, 0.0)
        hidden |= (coverage > 0) & ~np.isin(ids, list(names))
    assert not hidden.any()  # every ranked id is a bubble of the manifest
    for bubble_id in (0, 1):
        error = np.abs(decoded[bubble_id] - expected[bubble_id])
        # edges see the silhouette's facets and the samples' noise: small on average
        assert error.mean() < 0.02, bubble_id
        assert (
            np.abs(decoded[bubble_id].sum() - expected[bubble_id].sum())
            < 0.05 * expected[bubble_id].sum()
        )
    # particleid is the rank with the most coverage, not an average of the two
    rank0, most = ranks[0]
    assert set(np.unique(channels["particleid"][most > 0])) <= {0.0, 1.0}
    for value, name in names.items():
        assert (channels["particleid"][rank0 == value] == int(name.split("_")[1])).all()
    assert (ranks[0][1] >= ranks[1][1]).all()


def _by_id(bubbles):
    return {int(i): k for k, i in enumerate(bubbles.ids)}


def test_motion_vectors_follow_each_bubbles_simulated_motion_in_nukes_convention(
    write_scene, tmp_path, variant
):
    width, height = 96, 60
    scene = _render(write_scene, tmp_path, variant, "moving", _smooth_plate(width, height, 0.3))
    _, channels = read_exr(frame_paths(scene, 2)["exr"])
    states = dict(simulate.frames(scene, np.random.default_rng(scene.seed)))
    now, following, before = states[2], states[3], states[1]
    meshes = _meshes(scene, 2)
    _, _, _, forward = _axes(FRONT)
    moved = 0
    for mesh in meshes:
        k = _by_id(now)[mesh.bubble_id]
        centre = np.r_[now.centers[k], now.depths[k]]
        # the surface point the centre's camera ray meets: the mesh's nearest vertex on it
        offsets = mesh.vertices - centre
        along = offsets @ -forward
        lateral = np.linalg.norm(offsets - np.outer(along, -forward), axis=1)
        surface = centre - forward * along[lateral < 0.1].max()
        column, row = _project(surface, FRONT, width, height)
        pixel = int(row), int(column)
        for way, other in (("forward", following), ("backward", before)):
            index = _by_id(other)[mesh.bubble_id]
            there = np.r_[other.centers[index], other.depths[index]]
            to_column, to_row = _project(surface + there - centre, FRONT, width, height)
            expected = (to_column - column, row - to_row)  # v up
            got = (channels[f"{way}.u"][pixel], channels[f"{way}.v"][pixel])
            np.testing.assert_allclose(got, expected, atol=0.1)
            moved += np.hypot(*expected) > 0.5
    assert moved >= 2  # the bubbles do move on screen
    outside = channels["A"] == 0
    assert not any(
        channels[f"{way}.{axis}"][outside].any() for way in ("forward", "backward") for axis in "uv"
    )


def _smeared(alpha, forward, backward, shutter, steps=32):
    """VectorBlur: each pixel's alpha spread along its own motion over the shutter (backward
    vectors before the frame, forward after), splatted to the nearest pixel."""
    height, width = alpha.shape
    smeared = np.zeros_like(alpha)
    rows, columns = np.nonzero(alpha > 0)
    for time in shutter * ((np.arange(steps) + 0.5) / steps - 0.5):
        vectors = forward if time > 0 else backward
        u, v = vectors[0][rows, columns] * abs(time), vectors[1][rows, columns] * abs(time)
        to_rows = np.clip(np.rint(rows - v).astype(int), 0, height - 1)
        to_columns = np.clip(np.rint(columns + u).astype(int), 0, width - 1)
        np.add.at(smeared, (to_rows, to_columns), alpha[rows, columns] / steps)
    return smeared


def test_smearing_a_frame_along_its_vectors_approximates_its_motion_blurred_render(
    write_scene, tmp_path, jit_variant
):
    width, height = 96, 60
    plate = _smooth_plate(width, height, 0.3)
    fast = {"simulation.rise_speed": 0.5}
    sharp = _render(write_scene, tmp_path, jit_variant, "sharp", plate, changes=fast)
    blur = {**fast, "render.motion_blur": {"shutter": 1.0, "steps": 8}}
    blurred = _render(write_scene, tmp_path, jit_variant, "blurred", plate, changes=blur)
    _, frame = read_exr(frame_paths(sharp, 2)["exr"])
    _, streaked = read_exr(frame_paths(blurred, 2)["exr"])
    forward = (frame["forward.u"], frame["forward.v"])
    backward = (frame["backward.u"], frame["backward.v"])
    assert np.hypot(*forward)[frame["A"] > 0.5].mean() > 3  # pixels a frame: a visible streak
    smeared = _smeared(frame["A"], forward, backward, 1.0)
    before = np.abs(frame["A"] - streaked["A"]).sum()
    after = np.abs(smeared - streaked["A"]).sum()
    assert after < 0.5 * before


def test_depth_is_the_bubbles_inverse_depth_and_the_data_window_their_box(
    write_scene, tmp_path, variant
):
    width, height = 96, 60
    plate = _smooth_plate(width, height, 0.3)
    scene = _render(write_scene, tmp_path, variant, "window", plate)
    paths = frame_paths(scene, 2)
    header, channels = read_exr(paths["exr"])
    alpha = channels["A"]
    rows, columns = np.nonzero(alpha > 0)
    # the data window: the bubbles' box; the display window: the whole frame
    assert (header.x, header.y) == (columns.min(), rows.min())
    assert (header.width, header.height) == (np.ptp(columns) + 1, np.ptp(rows) + 1)
    assert (header.full_width, header.full_height) == (width, height)
    assert header.width * header.height < 0.5 * width * height
    # depth.Z is 1/z of the bubble only: 0 (infinitely far) where none covers the pixel
    seen = alpha > 0.99
    np.testing.assert_allclose(channels["depth.Z"][seen], 1.0 / channels["Z"][seen], rtol=1e-5)
    assert not channels["depth.Z"][alpha == 0].any()
    # the element over the plate, read back through its data window, is the PNG
    element = np.dstack([channels[c] for c in "RGBA"])
    composite, _ = read_image(paths["png"])

    encoded = np.clip(linear_to_srgb(over(element, plate)), 0.0, 1.0)
    np.testing.assert_allclose(encoded, composite, atol=1.5 / 255)
    assert header.getattribute("chromaticities") == pytest.approx(
        (0.64, 0.33, 0.30, 0.60, 0.15, 0.06, 0.3127, 0.3290), abs=1e-6
    )


def test_acescg_output_holds_the_same_picture_in_ap1_primaries(write_scene, tmp_path, jit_variant):
    width, height = 96, 60
    plate = _smooth_plate(width, height, 0.3)
    rec709 = _render(write_scene, tmp_path, jit_variant, "rec709", plate)
    acescg = _render(
        write_scene, tmp_path, jit_variant, "acescg", plate, changes={"output.colorspace": "acescg"}
    )
    header, channels = read_exr(frame_paths(acescg, 2)["exr"])
    _, reference = read_exr(frame_paths(rec709, 2)["exr"])
    assert header.getattribute("chromaticities") == pytest.approx(
        (0.713, 0.293, 0.165, 0.830, 0.128, 0.044, 0.32168, 0.33767), abs=1e-6
    )
    # Rec.709 to AP1, the published matrix (ACES TB-2014-004 and the CG config agree)
    to_ap1 = np.array(
        [[0.6131, 0.3395, 0.0474], [0.0702, 0.9164, 0.0134], [0.0206, 0.1096, 0.8698]]
    )
    covered = reference["A"] > 0.5
    expected = np.stack([reference[c] for c in "RGB"], axis=-1)[covered] @ to_ap1.T
    got = np.stack([channels[c] for c in "RGB"], axis=-1)[covered]
    # half floats keep 11 significant bits: a sun glint of 20 is stored to within 0.01
    np.testing.assert_allclose(got, expected, rtol=2**-10, atol=0.01)
    # the PNG shows the same picture
    np.testing.assert_allclose(
        read_image(frame_paths(acescg, 2)["png"])[0],
        read_image(frame_paths(rec709, 2)["png"])[0],
        atol=2.5 / 255,
    )


def test_the_usd_stage_holds_the_ply_frames_and_the_motion_as_velocities(
    write_scene, tmp_path, jit_variant
):
    from pxr import Usd, UsdGeom

    touching = [  # they merge
        {"center": [-0.5, 0.0], "radius": 0.6},
        {"center": [0.55, 0.1], "radius": 0.5},
    ]
    changes = {"frames.count": 12, "bubbles.placed": touching, "output.usd": True}
    scene = load_scene(write_scene(SCENE, changes=changes))
    list(run(scene, list(range(1, 13)), "all", jit_variant))
    stage = Usd.Stage.Open(str(usd_path(scene)))
    assert stage.GetTimeCodesPerSecond() == 24 and stage.GetFramesPerSecond() == 24
    assert (stage.GetStartTimeCode(), stage.GetEndTimeCode()) == (1, 12)
    assert stage.GetDefaultPrim().GetPath() == "/Bubbles"
    meshes = {
        int(UsdGeom.PrimvarsAPI(prim).GetPrimvar("bubble_id").Get()): UsdGeom.Mesh(prim)
        for prim in stage.Traverse()
        if prim.IsA(UsdGeom.Mesh)
    }
    states = dict(simulate.frames(scene, np.random.default_rng(scene.seed)))
    assert set(meshes) == {int(i) for state in states.values() for i in state.ids}
    merged = [i for i, m in meshes.items() if len(m.GetPrim().GetAttribute("bubble:parents").Get())]
    assert merged, "the two bubbles should merge within the 12 frames"
    from pxr import UsdValidation

    validators = UsdValidation.ValidationRegistry().GetOrLoadAllValidators()
    problems = UsdValidation.ValidationContext(validators).Validate(stage)
    assert not [problem.GetMessage() for problem in problems]  # usdchecker's validators pass
    import trimesh

    for frame in (1, 6, 12):
        ply = trimesh.load(frame_paths(scene, frame)["mesh"], process=False)
        shown = [
            bubble_id
            for bubble_id in sorted(meshes)
            if meshes[bubble_id].GetVisibilityAttr().Get(frame) != UsdGeom.Tokens.invisible
        ]
        assert shown == sorted(int(i) for i in states[frame].ids)
        points = np.concatenate(
            [np.array(meshes[i].GetPointsAttr().Get(frame)) for i in states[frame].ids]
        )
        np.testing.assert_allclose(points, ply.vertices, atol=1e-6)
        for bubble_id, mesh in meshes.items():
            own = np.array(mesh.GetPointsAttr().Get(frame)).reshape(-1, 3)
            if bubble_id not in shown:  # empty outside its life, for importers that ignore
                assert len(own) == 0 and len(mesh.GetFaceVertexIndicesAttr().Get(frame)) == 0
                continue
            extent = np.array(mesh.GetExtentAttr().Get(frame))
            np.testing.assert_allclose(extent, [own.min(axis=0), own.max(axis=0)], atol=1e-6)
    # between a bubble's last frame and its first hidden one, a renderer sampling the shutter
    # finds its held points inside its interpolated extent
    for bubble_id, mesh in meshes.items():
        burst = mesh.GetPrim().GetAttribute("bubble:burstFrame").Get()
        if burst < 12:
            held = np.array(mesh.GetPointsAttr().Get(burst + 0.5))
            low, high = np.array(mesh.GetExtentAttr().Get(burst + 0.5))
            assert (held >= low - 1e-6).all() and (held <= high + 1e-6).all(), bubble_id
    # velocities: the bubble's motion to the next frame, per second
    for bubble_id, mesh in meshes.items():
        prim = mesh.GetPrim()
        birth, burst = (prim.GetAttribute(f"bubble:{n}Frame").Get() for n in ("birth", "burst"))
        for frame in range(birth, burst):
            k, after = _by_id(states[frame]), _by_id(states[frame + 1])
            if bubble_id not in after:
                continue
            step = states[frame + 1].centers[after[bubble_id]] - states[frame].centers[k[bubble_id]]
            velocity = np.array(mesh.GetVelocitiesAttr().Get(frame))
            np.testing.assert_allclose(
                velocity[:, :2], np.tile(step * 24, (len(velocity), 1)), atol=1e-4
            )


def test_a_merged_bubble_meshed_round_goes_on_in_a_prim_of_its_own(tmp_path, jit_variant):
    """The default scene's merged bubbles relax round and get the round mesh, whose vertices
    lie elsewhere: each prim's samples move as its velocities say (so a renderer sampling
    between frames finds the bubble where it is, not 40 % smaller), a bubble re-meshed goes on
    in a second prim with its id, and on every frame one of its prims holds its points."""
    from pxr import Usd, UsdGeom

    shipped = load_scene(Path(__file__).resolve().parents[1] / "scenes" / "default.yaml")
    changes = {"render.resolution": [32, 18], "render.spp": 1, "render.noise": None}
    changes |= {"output.usd": True, "output.directory": str(tmp_path), "output.meshes": False}
    scene = with_overrides(shipped, changes)
    list(run(scene, list(range(1, 17)), "all", jit_variant))
    stage = Usd.Stage.Open(str(usd_path(scene)))
    prims: dict[int, list] = {}
    for prim in stage.Traverse():
        if prim.IsA(UsdGeom.Mesh):
            bubble_id = int(UsdGeom.PrimvarsAPI(prim).GetPrimvar("bubble_id").Get())
            prims.setdefault(bubble_id, []).append(UsdGeom.Mesh(prim))
    for meshes in prims.values():
        for mesh in meshes:
            frames = mesh.GetPointsAttr().GetTimeSamples()
            for frame, after in itertools.pairwise(frames):
                here = np.array(mesh.GetPointsAttr().Get(frame))
                there = np.array(mesh.GetPointsAttr().Get(after))
                if not len(here) or not len(there):
                    continue
                moved = here + np.array(mesh.GetVelocitiesAttr().Get(frame)) / 24
                radius = np.ptp(here, axis=0).max() / 2
                assert np.abs(there - moved).max() < 0.25 * radius, (mesh.GetPath(), frame)
    spanned = {i: meshes for i, meshes in prims.items() if len(meshes) > 1}
    assert spanned, "a merged bubble relaxes round within 16 frames"
    for meshes in spanned.values():
        assert [m.GetPrim().GetName() for m in meshes][1].endswith("_1")
        for frame in range(1, 17):
            holding = [len(m.GetPointsAttr().Get(frame) or []) > 0 for m in meshes]
            assert sum(holding) <= 1, frame  # one prim at a time holds the bubble


def test_the_stmap_footprint_is_the_plate_pixels_a_pixel_spans():
    """A map that shrinks the plate 3 times across and 2 times up (the lens of a bubble): each
    pixel spans 3 plate pixels, 0 where no path reached the plate, and a jump (the rim's turn
    from refraction to reflection) is not taken for a footprint."""
    from bubble_render.render.passes import stmap_footprint

    width, height = 40, 20
    columns, rows = np.meshgrid(np.arange(width) + 0.5, np.arange(height) + 0.5)
    stmap = np.dstack([0.1 + 3 * columns / width / 10, 0.9 - 2 * rows / height / 10])
    reached = np.ones((height, width), bool)
    reached[:, :5] = False
    stmap[:, 30:, 0] += 0.5  # an edge between columns 29 and 30
    footprint = stmap_footprint(stmap, reached, (width * 10, height * 10))
    np.testing.assert_allclose(footprint[:, 6:29], 3.0, rtol=1e-5)
    assert not footprint[:, :5].any()
    np.testing.assert_allclose(footprint[:, 29:31], 3.0, rtol=1e-5)  # the other neighbour
