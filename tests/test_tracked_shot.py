"""A tracked shot: a real lens, an animated camera, matchmoved cameras from USD and Nuke's
``.chan``, plate sequences, and the moving camera's own motion in the bubbles'."""

from __future__ import annotations

import math

import numpy as np
import OpenImageIO as oiio
import pytest

from bubble_render.errors import SceneError
from bubble_render.output import frame_paths
from bubble_render.pipeline import prepare, run
from bubble_render.render.camera import camera_at, frame_cameras
from bubble_render.render.images import linear_to_srgb, read_exr, read_image
from bubble_render.scene_file import parse_scene
from bubble_render.sim import simulate
from bubble_render.sim.mesh import build_meshes

WIDTH, HEIGHT = 160, 90
FRAMES = 5
#: where the track's camera looks, and from how far
LOOK_AT = np.array([0.0, 1.0, 0.0])
DISTANCE = 12.0
HORIZONTAL_FOV = 40.0


def _scene(
    folder,
    camera: str,
    extra: str = "",
    count: int = FRAMES,
    shot_start: int = 1,
    centre="0.2, 0.5",
):
    text = f"""\
version: 1
seed: 3
frames: {{count: {count}, shot_start: {shot_start}}}
bubbles: {{placed: [{{center: [{centre}], radius: 0.3}}]}}
render:
  resolution: [{WIDTH}, {HEIGHT}]
  spp: 16
  camera: {camera}
{extra}output: {{directory: {folder / "out"}, formats: [exr, png], meshes: false}}
"""
    path = folder / "scene.yaml"
    path.write_text(text)
    return parse_scene(text, source=path)


def _rotation(x: float, y: float, z: float) -> np.ndarray:
    """Camera to world of Nuke's default order ZXY (Ry Rx Rz), written out here from the
    axis rotations, not from the reader's."""
    cx, sx = math.cos(math.radians(x)), math.sin(math.radians(x))
    cy, sy = math.cos(math.radians(y)), math.sin(math.radians(y))
    cz, sz = math.cos(math.radians(z)), math.sin(math.radians(z))
    about_x = np.array([[1, 0, 0], [0, cx, -sx], [0, sx, cx]])
    about_y = np.array([[cy, 0, sy], [0, 1, 0], [-sy, 0, cy]])
    about_z = np.array([[cz, -sz, 0], [sz, cz, 0], [0, 0, 1]])
    return about_y @ about_x @ about_z


def _track() -> list[tuple[int, np.ndarray, np.ndarray, tuple[float, float, float]]]:
    """A camera that swings round and rolls while it looks at `LOOK_AT`: (frame, centre,
    camera to world, Euler angles) a frame."""
    poses = []
    for frame in range(1, FRAMES + 1):
        angles = (-4.0 + 1.5 * frame, 12.0 - 5.0 * frame, 3.0 * frame)
        rotation = _rotation(*angles)
        poses.append((frame, LOOK_AT + rotation[:, 2] * DISTANCE, rotation, angles))
    return poses


def _write_chan(path) -> None:
    vertical = 2 * math.degrees(
        math.atan(math.tan(math.radians(HORIZONTAL_FOV / 2)) * HEIGHT / WIDTH)
    )
    lines = [
        " ".join(f"{value:.9f}" for value in (frame, *centre, *angles, vertical))
        for frame, centre, _, angles in _track()
    ]
    path.write_text("\n".join(lines) + "\n")


#: a Y-up world's point (x, y, z) in a Z-up stage: (x, -z, y)
TO_Z_UP = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])


def _write_usd(path, z_up: bool = False) -> None:
    from pxr import Gf, Usd, UsdGeom

    stage = Usd.Stage.CreateNew(str(path))
    UsdGeom.SetStageMetersPerUnit(stage, 0.01)  # centimetres, as the paper's scenes are
    UsdGeom.SetStageUpAxis(stage, UsdGeom.Tokens.z if z_up else UsdGeom.Tokens.y)
    turn = TO_Z_UP if z_up else np.eye(3)
    camera = UsdGeom.Camera.Define(stage, "/shot/camera")
    aperture = 36.0
    camera.CreateHorizontalApertureAttr(aperture)
    focal = aperture / (2 * math.tan(math.radians(HORIZONTAL_FOV / 2)))
    camera.CreateFocalLengthAttr(focal)
    transform = camera.AddTransformOp()
    for frame, centre, rotation, _ in _track():
        # USD's matrices act on row vectors: the camera's axes are the rows
        matrix = np.eye(4)
        matrix[:3, :3] = (turn @ rotation).T
        matrix[3, :3] = turn @ centre
        transform.Set(Gf.Matrix4d(matrix.tolist()), Usd.TimeCode(frame))
    stage.GetRootLayer().Save()


def _projected(point: np.ndarray, centre: np.ndarray, rotation: np.ndarray) -> np.ndarray:
    """The pixel (column, row from the top) where a pinhole at `centre`, turned by `rotation`,
    with `HORIZONTAL_FOV`, sees `point`."""
    seen = rotation.T @ (point - centre)
    focal = WIDTH / 2 / math.tan(math.radians(HORIZONTAL_FOV / 2))
    return np.array(
        [WIDTH / 2 + focal * seen[0] / -seen[2], HEIGHT / 2 - focal * seen[1] / -seen[2]]
    )


def _alpha_centre(path) -> np.ndarray:
    alpha = read_exr(path)[1]["A"].astype(np.float64)
    rows, columns = np.indices(alpha.shape) + 0.5
    return np.array([(alpha * columns).sum(), (alpha * rows).sum()]) / alpha.sum()


@pytest.mark.slow
@pytest.mark.parametrize("kind", ["usd", "chan"])
def test_a_bubble_lands_where_the_imported_camera_projects_it(tmp_path, kind, jit_variant):
    track = tmp_path / ("shot.usda" if kind == "usd" else "shot.chan")
    (_write_usd if kind == "usd" else _write_chan)(track)
    scene = _scene(tmp_path, f"{{track: {track.name}, focus_distance: {DISTANCE}}}")
    frames = list(range(1, FRAMES + 1))
    list(run(scene, frames, "all", jit_variant))
    states = dict(simulate.frames(scene, np.random.default_rng(scene.seed)))
    for frame, centre, rotation, _ in _track():
        [mesh] = build_meshes(states[frame], scene.mesh.profile_points, scene.mesh.segments)
        expected = _projected(mesh.vertices.astype(np.float64).mean(axis=0), centre, rotation)
        measured = _alpha_centre(frame_paths(scene, frame)["exr"])
        assert np.abs(measured - expected).max() < 0.5, (frame, measured, expected)


def test_usd_and_chan_of_one_track_give_the_same_cameras(tmp_path):
    """The track as a .chan, as a Y-up USD stage and as a Z-up one: the same cameras."""
    _write_usd(tmp_path / "shot.usda")
    _write_usd(tmp_path / "upright.usda", z_up=True)
    _write_chan(tmp_path / "shot.chan")
    cameras = [
        frame_cameras(_scene(tmp_path, f"{{track: {name}, focus_distance: 12}}"), range(1, 6))
        for name in ("shot.chan", "shot.usda", "upright.usda")
    ]
    for frame in range(1, FRAMES + 1):
        chan = cameras[0][frame]
        for usd in (cameras[1][frame], cameras[2][frame]):
            np.testing.assert_allclose(usd.axes(), chan.axes(), atol=1e-9)
            np.testing.assert_allclose(usd.position, chan.position, atol=1e-9)
            assert usd.fov == pytest.approx(chan.fov, abs=1e-5)  # USD's lens is float32


def test_a_track_in_centimetres_lands_in_a_scene_in_metres(tmp_path):
    (tmp_path / "shot.chan").write_text("1 100 0 1000 0 0 0 30\n2 200 0 1000 0 0 0 30\n")
    scene = _scene(
        tmp_path,
        "{track: shot.chan, track_metres_per_unit: 0.01, focus_distance: 2}",
        "  water: {metres_per_unit: 1}\n",
        count=2,
    )
    assert frame_cameras(scene, [2])[2].position == pytest.approx((2.0, 0.0, 10.0))


@pytest.mark.parametrize(
    ("lens", "fov"),
    [
        # the pinhole's field of view: 2 atan(width / (2 f)), the sensor's width
        ("focal_length: 35", 2 * math.degrees(math.atan(36 / 70))),
        ("focal_length: 35, sensor_width: 24.89", 2 * math.degrees(math.atan(24.89 / 70))),
        ("focal_length: 50, filmback: alexa-mini-lf", 2 * math.degrees(math.atan(36.70 / 100))),
        ("fov: 55", 55.0),
    ],
)
def test_a_lens_gives_the_field_of_view_of_its_filmback(tmp_path, lens, fov):
    scene = _scene(tmp_path, f"{{{lens}, position: [0, 0, 9]}}")
    assert camera_at(scene).fov == pytest.approx(fov)


def test_an_f_stop_gives_the_lens_radius_in_scene_units(tmp_path):
    # f / (2 N): a 50 mm lens at f/2 is 12.5 mm across the radius, in a scene in centimetres
    scene = _scene(
        tmp_path,
        "{focal_length: 50, f_stop: 2, position: [0, 0, 9]}",
        "  water: {metres_per_unit: 0.01}\n",
    )
    assert camera_at(scene).aperture == pytest.approx(1.25)


@pytest.mark.parametrize(
    ("camera", "message"),
    [
        ("{fov: 40, focal_length: 35}", "give fov or focal_length, not both"),
        ("{aperture: 0.1, f_stop: 2.8, focal_length: 35}", "give aperture or f_stop"),
        ("{sensor_width: 24}", "sensor_width needs a focal_length"),
        ("{f_stop: 2}", "f_stop needs a focal_length"),
        ("{focal_length: 35, sensor_width: 24, filmback: super-35}", "give sensor_width or"),
        ("{filmback: imax, focal_length: 35}", "render.camera.filmback"),
        ("{track: a.chan, keys: [{frame: 1, position: [0, 0, 9], target: [0, 0, 0]}]}", "not"),
        (
            "{keys: [{frame: 3, position: [0, 0, 9], target: [0, 0, 0]}, "
            "{frame: 2, position: [0, 0, 8], target: [0, 0, 0]}]}",
            "keys must be in order of frame",
        ),
    ],
)
def test_a_camera_that_says_a_thing_twice_or_half_is_refused(tmp_path, camera, message):
    with pytest.raises(SceneError, match=r"render\.camera") as caught:
        _scene(tmp_path, camera)
    assert message in str(caught.value)


def test_keys_pass_through_their_poses_smoothly_and_hold_past_the_ends(tmp_path):
    keys = [(2, (0.0, 0.0, 10.0)), (6, (4.0, 1.0, 9.0)), (10, (6.0, 0.0, 12.0))]
    written = ", ".join(
        f"{{frame: {frame}, position: {list(position)}, target: [0, 0, 0]}}"
        for frame, position in keys
    )
    scene = _scene(tmp_path, f"{{keys: [{written}]}}", count=12)
    cameras = frame_cameras(scene, range(1, 13))
    for frame, position in keys:
        assert cameras[frame].position == pytest.approx(position)
    assert cameras[1] == cameras[2] and cameras[12] == cameras[10]
    # a spline through them, not a polyline: the velocity changes little across the middle key
    track = np.array([cameras[frame].position for frame in range(2, 11)])
    before, after = track[4] - track[3], track[5] - track[4]
    polyline = np.subtract(keys[2][1], keys[1][1]) / 4 - np.subtract(keys[1][1], keys[0][1]) / 4
    assert np.linalg.norm(after - before) < 0.5 * np.linalg.norm(polyline)


def _plates(folder, colours) -> None:
    (folder / "plates").mkdir()
    for frame, colour in enumerate(colours, start=1001):
        pixels = np.tile(np.asarray(colour, np.float32), (HEIGHT, WIDTH, 1))
        assert oiio.ImageBuf(pixels).write(str(folder / f"plates/shot.{frame}.exr"))


def test_each_frame_renders_over_its_own_plate_and_the_light_made_from_it(tmp_path, variant):
    """Frames 1 and 2 over a red and a blue plate (shot frames 1001 and 1002): the composite
    shows each frame's plate, and with light made from the plate the bubble's reflections
    turn from red to blue with it."""
    red, blue = (0.6, 0.1, 0.1), (0.1, 0.1, 0.6)
    _plates(tmp_path, [red, blue])
    scene = _scene(
        tmp_path,
        "{position: [0, 0, 9], target: [0.2, 0.5, 0]}",
        "  background: plates/shot.####.exr\n  environment: {image: plate}\n",
        count=2,
        shot_start=1001,
    )
    list(run(scene, [1, 2], "all", variant))
    for frame, colour in ((1, red), (2, blue)):
        corner = read_image(frame_paths(scene, frame)["png"])[0][0, 0, :3]
        np.testing.assert_allclose(corner, linear_to_srgb(np.array(colour)), atol=1 / 255)
        layers = read_exr(frame_paths(scene, frame)["exr"])[1]
        covered = layers["A"] > 0.9
        reflected = np.array([layers[f"reflect.{c}"][covered].mean() for c in "RGB"])
        tint = reflected[0] / reflected[2]
        assert (tint > 2) if colour == red else (tint < 0.5), (frame, reflected)


def test_a_still_bubble_under_a_panning_camera_moves_as_the_pan_does(tmp_path, jit_variant):
    """A bubble standing still in the world and a camera turning about its vertical: the
    forward vectors are the pan's image motion of the bubble's centre, from the projection of
    the two frames' cameras."""
    from bubble_render.render.camera import FrameCamera
    from bubble_render.render.lighting import environment_pixels
    from bubble_render.render.sequence import SequenceRenderer
    from bubble_render.render.shot import Shot, meshes_in_view, motion_in_view
    from bubble_render.sim.trajectory import FrameMotion

    scene = _scene(tmp_path, "{position: [0, 0, 9], target: [0, 0, 0]}")
    [mesh] = build_meshes(dict(simulate.frames(scene, np.random.default_rng(0)))[1], 45, 36)
    centre = mesh.vertices.astype(np.float64).mean(axis=0)

    def turned(degrees: float) -> FrameCamera:
        turn = math.radians(degrees)
        target = (9 * math.sin(turn), 0.0, 9 - 9 * math.cos(turn))
        return FrameCamera((0.0, 0.0, 9.0), target, (0.0, 1.0, 0.0), HORIZONTAL_FOV)

    cameras = {1: turned(0.0), 2: turned(-1.5), 3: turned(-3.0)}
    shot = Shot(scene, cameras)
    plate = np.full((HEIGHT, WIDTH, 3), 0.2, np.float32)
    renderer = SequenceRenderer(
        scene, shot.reference, plate, environment_pixels(scene, plate, cameras[1]), jit_variant
    )
    views = (shot.view(1), shot.view(2), shot.view(3))
    still = FrameMotion(np.zeros((1, 3)), np.zeros((1, 3)))
    result = renderer.render(
        meshes_in_view([mesh], views[1]),
        seed=1,
        motion=motion_in_view(centre[None], still, views),
    )
    rotations = {frame: camera.axes() for frame, camera in cameras.items()}
    here = _projected(centre, np.array(cameras[2].position), rotations[2])
    there = _projected(centre, np.array(cameras[3].position), rotations[3])
    expected = (there - here) * [1, -1]  # u to the right, v up
    covered = result.coverage > 0.99
    forward = result.vectors[..., :2][covered]
    assert np.abs(np.median(forward, axis=0) - expected).max() < 0.2, (forward.mean(0), expected)
    assert abs(expected[0]) > 2  # the pan moves it by some pixels


def test_a_moving_camera_over_a_plate_sequence_compiles_one_kernel(tmp_path, jit_variant):
    import drjit as dr

    from bubble_render import render_loop

    _plates(tmp_path, [(0.2, 0.3, 0.4), (0.3, 0.3, 0.3), (0.4, 0.3, 0.2)])
    scene = _scene(
        tmp_path,
        "{keys: [{frame: 1, position: [-1, 0, 9], target: [0, 0.5, 0]}, "
        "{frame: 3, position: [1, 0.5, 8], target: [0.3, 0.5, 0]}]}",
        "  background: plates/shot.####.exr\n  environment: {image: plate}\n",
        count=3,
        shot_start=1001,
    )
    render_loop.KEPT.clear()
    dr.set_flag(dr.JitFlag.KernelHistory, True)
    try:
        dr.kernel_history()  # clear
        per_frame = []
        for _ in run(scene, [1, 2, 3], "all", jit_variant):
            per_frame.append(
                {
                    kernel["hash"]
                    for kernel in dr.kernel_history()
                    if kernel["type"] == dr.KernelType.JIT and kernel["operation_count"] > 500
                }
            )
    finally:
        dr.set_flag(dr.JitFlag.KernelHistory, False)
    assert len(set().union(*per_frame)) == 1


def test_overscan_renders_past_the_plates_frame_into_the_data_window(tmp_path, jit_variant):
    """A bubble astride the frame's right edge: with 16 pixels of overscan, its part outside
    the frame is in the EXR's data window beyond the display window (which the official
    OpenEXR reader reports as the plate's frame), its part inside is what the render without
    overscan shows, and the PNG is the plate's frame."""
    import OpenEXR

    half_width = 9 * math.tan(math.radians(HORIZONTAL_FOV / 2))  # at the bubble's depth
    alphas, windows = {}, {}
    for margin in (0, 16):
        folder = tmp_path / str(margin)
        folder.mkdir()
        camera = "{position: [0, 0, 9], target: [0, 0, 0]}"
        scene = _scene(folder, camera, f"  overscan: {margin}\n", centre=f"{half_width}, 0")
        list(run(scene, [1], "all", jit_variant))
        paths = frame_paths(scene, 1)
        with OpenEXR.File(str(paths["exr"])) as exr:
            header = exr.header()
            windows[margin] = (header["displayWindow"], header["dataWindow"])
            alphas[margin] = exr.channels()["RGBA"].pixels[..., 3].astype(np.float64)
        assert read_image(paths["png"])[0].shape[:2] == (HEIGHT, WIDTH)
    for display, _ in windows.values():
        assert [list(corner) for corner in display] == [[0, 0], [WIDTH - 1, HEIGHT - 1]]
    (low, high), wide = windows[16][1], alphas[16]
    assert high[0] > WIDTH - 1 and high[0] <= WIDTH - 1 + 16  # into the overscan, no further
    # the data window's pixel (x, y) is the array's (x - low.x, y - low.y)
    beyond = wide[:, WIDTH - low[0] :]
    assert beyond.sum() > 20  # pixels of the bubble past the frame's edge
    inside = wide[:, : WIDTH - low[0]].sum()
    assert inside == pytest.approx(alphas[0].sum(), rel=0.03)


def _render_distorted(folder, distortion: str, jit_variant, overscan: int = 24):
    """Frame 1 of a bubble off the frame's centre, with `overscan` and `output.distortion`:
    the undistorted and the distorted EXRs' alpha (their data windows laid in the canvas and
    in the frame), the distorted PNG's size."""
    import OpenEXR

    half_width = 9 * math.tan(math.radians(HORIZONTAL_FOV / 2))
    centre = f"{0.75 * half_width}, {0.45 * half_width * HEIGHT / WIDTH}"
    scene = _scene(
        folder,
        "{position: [0, 0, 9], target: [0, 0, 0]}",
        f"  overscan: {overscan}\n",
        centre=centre,
    )
    text = (
        (folder / "scene.yaml")
        .read_text()
        .replace("output: {", f"output: {{distortion: {distortion}, ")
    )
    (folder / "scene.yaml").write_text(text)
    scene = parse_scene(text, source=folder / "scene.yaml")
    list(run(scene, [1], "all", jit_variant))
    paths = frame_paths(scene, 1)
    alphas = {}
    for kind, width, height, shift in (
        ("exr", WIDTH + 2 * overscan, HEIGHT + 2 * overscan, overscan),
        ("distorted exr", WIDTH, HEIGHT, 0),
    ):
        with OpenEXR.File(str(paths[kind])) as exr:
            (x0, y0), (x1, y1) = exr.header()["dataWindow"]
            alpha = np.zeros((height, width))
            window = exr.channels()["RGBA"].pixels[..., 3]
            alpha[y0 + shift : y1 + 1 + shift, x0 + shift : x1 + 1 + shift] = window
        alphas[kind] = alpha
    return alphas, read_image(paths["distorted png"])[0].shape[:2]


def _centroid(alpha: np.ndarray) -> np.ndarray:
    rows, columns = np.indices(alpha.shape)
    return np.array([(alpha * columns).sum(), (alpha * rows).sum()]) / alpha.sum()


def test_an_stmap_distorts_every_pixel_by_its_own_offset(tmp_path, jit_variant):
    """An STMap that takes each pixel's light from 3 pixels to its right and 2 below moves the
    bubble 3 pixels left and 2 up; the identity STMap leaves it where it is."""
    columns, rows = np.meshgrid(np.arange(WIDTH) + 0.5, np.arange(HEIGHT) + 0.5)
    moved = {}
    for name, (right, down) in {"identity": (0, 0), "shifted": (3, 2)}.items():
        folder = tmp_path / name
        folder.mkdir()
        stmap = np.dstack(
            [(columns + right) / WIDTH, 1 - (rows + down) / HEIGHT, np.zeros_like(rows)]
        ).astype(np.float32)
        assert oiio.ImageBuf(stmap).write(str(folder / "distort.exr"))
        alphas, size = _render_distorted(folder, "{stmap: distort.exr}", jit_variant)
        assert size == (HEIGHT, WIDTH)
        undistorted = _centroid(alphas["exr"]) - 24  # the frame's coordinates
        moved[name] = _centroid(alphas["distorted exr"]) - undistorted
    np.testing.assert_allclose(moved["identity"], [0, 0], atol=0.02)
    np.testing.assert_allclose(moved["shifted"], [-3, -2], atol=0.05)


def test_a_lens_model_distorts_and_its_own_inverse_undoes_it(tmp_path, jit_variant):
    """Barrel distortion from the radial-tangential model, then undone by an STMap made here
    from the model's published formula (where each undistorted pixel is seen), sampled by
    scipy: the bubble comes back within 0.5 pixels, after the distortion moved it by several."""
    from scipy.ndimage import map_coordinates

    k1, k2, p1, p2 = -0.5, 0.1, 0.004, -0.003
    alphas, _ = _render_distorted(
        tmp_path, f"{{k1: {k1}, k2: {k2}, p1: {p1}, p2: {p2}}}", jit_variant
    )
    focal = WIDTH / 2 / math.tan(math.radians(HORIZONTAL_FOV / 2))
    columns, rows = np.meshgrid(np.arange(WIDTH) + 0.5, np.arange(HEIGHT) + 0.5)
    x, y = (columns - WIDTH / 2) / focal, (rows - HEIGHT / 2) / focal  # OpenCV's: y down
    r2 = x * x + y * y
    radial = 1 + k1 * r2 + k2 * r2 * r2
    seen_x = x * radial + 2 * p1 * x * y + p2 * (r2 + 2 * x * x)
    seen_y = y * radial + p1 * (r2 + 2 * y * y) + 2 * p2 * x * y
    # the undistorted pixel's light in the distorted frame: its column and row (centres at n)
    where = [seen_y * focal + HEIGHT / 2 - 0.5, seen_x * focal + WIDTH / 2 - 0.5]
    undone = map_coordinates(alphas["distorted exr"], where, order=1, mode="constant")
    original = _centroid(alphas["exr"][24:-24, 24:-24])
    assert np.abs(_centroid(alphas["distorted exr"]) - original).max() > 2
    assert np.abs(_centroid(undone) - original).max() < 0.5


def _pattern(columns: np.ndarray, rows: np.ndarray) -> np.ndarray:
    """A detailed, smooth linear picture at (column, row) of the undistorted frame."""
    return np.dstack(
        [
            0.45 + 0.35 * np.sin(columns / 5.1) * np.cos(rows / 4.3),
            0.4 + 0.3 * np.cos(columns / 7.9 + rows / 6.1),
            0.5 + 0.3 * np.sin(rows / 5.3),
        ]
    ).astype(np.float32)


def test_a_distorted_plate_is_seen_undistorted_through_the_bubbles(tmp_path, jit_variant):
    """Footage filmed through a barrel lens, rendered with that lens' STMap, is laid out
    undistorted behind the bubble: the undistorted frame, bubble and all, is the one a camera
    without distortion renders over the footage as that camera would film it, not the one
    over the footage as it is; and the distorted frame is composited over the footage as it
    is, pixel for pixel where there is no bubble."""
    columns, rows = np.meshgrid(np.arange(WIDTH) + 0.5, np.arange(HEIGHT) + 0.5)
    # the lens: a distorted pixel's light comes from further out in the undistorted frame
    across = np.hypot(columns - WIDTH / 2, rows - HEIGHT / 2) / (WIDTH / 2)
    spread = 1 + 0.08 * across**2
    source_columns = WIDTH / 2 + (columns - WIDTH / 2) * spread
    source_rows = HEIGHT / 2 + (rows - HEIGHT / 2) * spread
    plates = {
        "filmed": _pattern(source_columns, source_rows),
        "undistorted": _pattern(columns, rows),
    }
    stmap = np.dstack([source_columns / WIDTH, 1 - source_rows / HEIGHT, np.zeros_like(rows)])
    assert oiio.ImageBuf(stmap.astype(np.float32)).write(str(tmp_path / "distort.exr"))
    composites, alpha = {}, None
    for name, plate, distortion in (
        ("laid out", "filmed", "distortion: {stmap: ../distort.exr}, "),
        ("pinhole", "undistorted", ""),
        ("as it is", "filmed", ""),
    ):
        folder = tmp_path / name.replace(" ", "-")
        folder.mkdir()
        assert oiio.ImageBuf(plates[plate]).write(str(folder / "plate.exr"))
        scene = _scene(
            folder,
            "{position: [0, 0, 9], target: [0, 0, 0]}",
            "  background: plate.exr\n  overscan: 16\n",
            centre="2.3, 0.8",  # towards a corner, where the lens bends the most
        )
        text = (folder / "scene.yaml").read_text().replace("radius: 0.3", "radius: 0.7")
        text = text.replace("output: {", "output: {" + distortion)
        (folder / "scene.yaml").write_text(text)
        scene = parse_scene(text, source=folder / "scene.yaml")
        list(run(scene, [1], "all", jit_variant))
        paths = frame_paths(scene, 1)
        composites[name] = read_image(paths["png"])[0]
        if name == "laid out":
            layers = read_exr(paths["exr"])[1]  # over the plate's frame
            alpha = layers["A"]
            # the pixels whose light the bubble brings from inside the plate's frame, which
            # the plain camera's plate shows too (beyond it, the edge repeated)
            seen = sum(layers[f"transmit.{c}"] for c in "RGB") > 0
            for axis in ("u", "v"):
                seen &= (layers[f"stmap.{axis}"] > 0.02) & (layers[f"stmap.{axis}"] < 0.98)
            distorted_png = read_image(paths["distorted png"])[0]
            distorted_alpha = read_exr(paths["distorted exr"])[1]["A"]
    assert alpha is not None
    bubble = (alpha > 0.5) & seen
    assert bubble.sum() > 200

    def difference(name: str, where: np.ndarray) -> float:
        return float(np.abs(composites["laid out"] - composites[name])[where].mean())

    everywhere = np.ones_like(bubble)
    for where in (everywhere, bubble):
        assert difference("pinhole", where) < 0.01
        assert difference("as it is", where) > 4 * difference("pinhole", where)
    clear = distorted_alpha == 0
    expected = np.round(linear_to_srgb(plates["filmed"]) * 255)
    assert np.abs(np.round(distorted_png * 255) - expected)[clear].max() <= 1


def test_a_pinhole_ignores_a_tracked_focus_pull_and_a_lens_follows_it(tmp_path):
    """A USD camera whose focusDistance changes: its first frame's is the distance the camera
    looks; a pinhole has no focus to pull, a lens with an fStop pulls it frame by frame."""
    usd = """#usda 1.0
def Camera "shot"
{
    float focalLength = 35
    float horizontalAperture = 36
    float focusDistance.timeSamples = { 1: 10, 3: 14 }
    %s
    double3 xformOp:translate = (0, 0, 10)
    uniform token[] xformOpOrder = ["xformOp:translate"]
}
"""
    (tmp_path / "pinhole.usda").write_text(usd % "")
    (tmp_path / "lens.usda").write_text(usd % "float fStop = 2.8")
    cameras = frame_cameras(_scene(tmp_path, "{track: pinhole.usda}", count=3), range(1, 4))
    assert cameras[1].target == pytest.approx((0.0, 0.0, 0.0))  # 10 in front of it
    assert cameras[3].target == cameras[1].target
    assert cameras[1].lens() == cameras[3].lens()
    scene = _scene(tmp_path, "{track: lens.usda}", count=3)
    lens = frame_cameras(scene, range(1, 4))
    assert [lens[frame].focus_distance for frame in (1, 2, 3)] == pytest.approx([10, 12, 14])
    # f / 2N of a 35 mm lens, in scene units
    assert lens[1].aperture == pytest.approx(0.035 / (2 * 2.8) / scene.metres_per_unit)


def test_a_keyed_roll_turns_the_camera_as_a_chan_rotation_about_z_does(tmp_path):
    """Keys rolled by 30 degrees, and a .chan camera at the same place turned 30 degrees about
    its z (Nuke's rz; the camera looks along -z): the same camera."""
    (tmp_path / "shot.chan").write_text("1 0 0 9 0 0 30 30\n2 0 0 9 0 0 30 30\n")
    keys = "{keys: [{frame: 1, position: [0, 0, 9], target: [0, 0, 0], roll: 30}]}"
    keyed = frame_cameras(_scene(tmp_path, keys, count=2), [1])[1]
    tracked = frame_cameras(
        _scene(tmp_path, "{track: shot.chan, focus_distance: 9}", count=2), [1]
    )[1]
    np.testing.assert_allclose(keyed.axes(), tracked.axes(), atol=1e-12)
    np.testing.assert_allclose(keyed.axes(), _rotation(0, 0, 30), atol=1e-12)


def test_a_renderer_kept_from_a_moving_run_renders_a_still_frame_as_a_fresh_one(
    tmp_path, jit_variant
):
    """Frames 1 to 5 with the camera moving from frame 3 on, then frame 1 again in the same
    process: the renderer kept from the first run (its last frame's view on it) renders frame
    1 as a fresh one does."""
    from bubble_render import render_loop

    keys = (
        "{keys: [{frame: 3, position: [0, 0, 9], target: [0, 0.5, 0]}, "
        "{frame: 5, position: [2, 1, 8], target: [0.5, 0.5, 0]}]}"
    )
    scene = _scene(tmp_path, keys, "  lights: [{type: disc, position: [0, 6, 2], size: 1}]\n")
    render_loop.KEPT.clear()
    list(run(scene, [1], "all", jit_variant))
    fresh = read_exr(frame_paths(scene, 1)["exr"])[1]
    list(run(scene, [1, 2, 3, 4, 5], "all", jit_variant, overwrite=True))
    list(run(scene, [1], "all", jit_variant, overwrite=True))
    again = read_exr(frame_paths(scene, 1)["exr"])[1]
    for name in ("reflect.R", "reflect.G", "reflect.B", "A"):
        np.testing.assert_array_equal(again[name], fresh[name])


def _zoomed_scene(folder, lens: str, keys: tuple[str, str], extra: str = ""):
    """A bubble off the view's centre, filmed from 9 units by a keyed camera whose keys
    (frames 1 and 3) carry `keys`' lens values, through `extra`'s render keys."""
    return _scene(
        folder,
        f"{{{lens}keys: [{{frame: 1, position: [0, 0.5, 9], target: [0, 0.5, 0], {keys[0]}}}, "
        f"{{frame: 3, position: [0, 0.5, 9], target: [0, 0.5, 0], {keys[1]}}}]}}",
        extra,
        count=3,
        centre="0.6, 0.5",
    )


#: a zoom from 35 to 70 mm at f/8 through absorbing water: the lens radius, the plate's margin
#: and the water's path to each plate texel all change with the focal length
ZOOM = ("f_stop: 8, focus_distance: 9, ", ("focal_length: 35", "focal_length: 70"))
ZOOM_WATER = "  water: {absorption: true}\n"


def test_a_keyed_zoom_renders_each_frame_with_its_own_field_of_view(tmp_path, jit_variant):
    """Keys zooming from 35 to 70 mm on a full-frame filmback: on frames 1 and 3 the bubble
    lands where the test's own pinhole of that focal length projects it, frame 2 lies
    between, and the zoom compiles one kernel."""
    import drjit as dr

    from bubble_render import render_loop

    scene = _zoomed_scene(tmp_path, *ZOOM, ZOOM_WATER)
    render_loop.KEPT.clear()
    dr.set_flag(dr.JitFlag.KernelHistory, True)
    try:
        dr.kernel_history()  # clear
        kernels = set()
        for _ in run(scene, [1, 2, 3], "all", jit_variant):
            kernels |= {
                kernel["hash"]
                for kernel in dr.kernel_history()
                if kernel["type"] == dr.KernelType.JIT and kernel["operation_count"] > 500
            }
    finally:
        dr.set_flag(dr.JitFlag.KernelHistory, False)
    assert len(kernels) == 1
    states = dict(simulate.frames(scene, np.random.default_rng(scene.seed)))
    columns = {}
    for frame, focal_length in ((1, 35.0), (2, None), (3, 70.0)):
        measured = _alpha_centre(frame_paths(scene, frame)["exr"])
        columns[frame] = measured[0]
        if focal_length is None:
            continue
        [mesh] = build_meshes(states[frame], scene.mesh.profile_points, scene.mesh.segments)
        seen = mesh.vertices.astype(np.float64).mean(axis=0) - np.array([0.0, 0.5, 9.0])
        focal = WIDTH * focal_length / 36.0  # pixels: the filmback's 36 mm across the width
        expected = [WIDTH / 2 + focal * seen[0] / -seen[2], HEIGHT / 2 - focal * seen[1] / -seen[2]]
        assert np.abs(measured - expected).max() < 0.5, (frame, measured, expected)
    assert columns[1] < columns[2] < columns[3]


def test_a_zoomed_frame_renders_as_a_camera_holding_its_lens_and_alone_as_in_the_shot(
    tmp_path, variant
):
    """Frame 3 of the zoom (70 mm, its lens radius, the water's path to the plate laid out for
    its view) is what a camera holding 70 mm renders, in every layer; and frame 3 rendered
    alone (a farm's chunk) is the whole run's frame 3, bit for bit: the renderer makes room
    for the shot's lenses, not the run's."""
    from bubble_render import render_loop

    extra = ZOOM_WATER
    scene = _zoomed_scene(tmp_path, *ZOOM, extra)
    lenses = prepare(scene, [1], "all").lenses
    render_loop.KEPT.clear()
    list(run(scene, [1, 2, 3], "all", variant))
    zoomed = read_exr(frame_paths(scene, 3)["exr"])[1]
    # frame 1 alone makes room for frame 3's lens too, though it renders none of its neighbours
    focal_lengths = [36.0 / 2 / math.tan(math.radians(camera.fov / 2)) for camera in lenses]
    assert sorted(focal_lengths) == pytest.approx([35.0, 52.5, 70.0])
    for name, keys in (("held", ("focal_length: 70", "focal_length: 70")), ("alone", ZOOM[1])):
        (tmp_path / name).mkdir()
        other = _zoomed_scene(tmp_path / name, ZOOM[0], keys, extra)
        render_loop.KEPT.clear()
        list(run(other, [3], "all", variant))
        layers = read_exr(frame_paths(other, 3)["exr"])[1]
        for layer in ("R", "G", "B", "A", "stmap.u", "stmap.v", "reflect.G", "transmit.G"):
            if name == "alone":
                np.testing.assert_array_equal(zoomed[layer], layers[layer], err_msg=layer)
            else:
                np.testing.assert_allclose(zoomed[layer], layers[layer], atol=2e-3, err_msg=layer)


def test_a_keyed_focus_pull_blurs_the_bubble_as_it_leaves_the_focus(tmp_path, jit_variant):
    """A 50 mm lens at f/8 focused on the bubble at frame 1 and pulled to 4 units by frame 3:
    the bubble's soft rim (alpha between 0.05 and 0.95) widens as the focus leaves it."""
    scene = _zoomed_scene(
        tmp_path,
        "focal_length: 50, f_stop: 8, ",
        ("focus_distance: 9", "focus_distance: 4"),
    )
    list(run(scene, [1, 2, 3], "all", jit_variant))
    rims = []
    for frame in (1, 2, 3):
        alpha = read_exr(frame_paths(scene, frame)["exr"])[1]["A"]
        rims.append(int(((alpha > 0.05) & (alpha < 0.95)).sum()))
    assert rims[0] < rims[1] < rims[2], rims
    assert rims[2] > 3 * rims[0], rims
