"""The scene file's camera as geometry, frame by frame: where it is and looks, its lens, what it
sees of a bubble, the camera a scene without one gets, and how a moving camera's frame maps
into the view the renderer keeps (`view_transform`)."""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np
from scipy.interpolate import CubicSpline, PchipInterpolator

from bubble_render.errors import SceneError
from bubble_render.render.track import Track, TrackError, read_track
from bubble_render.scene import DEFAULT_FOV, Camera, Scene
from bubble_render.sim.bubbles import Bubbles

__all__ = [
    "FrameCamera",
    "camera_at",
    "default_camera",
    "frame_cameras",
    "pixel_cosines",
    "pixels_across",
    "shot_lenses",
    "up_vector",
    "view_transform",
]


@dataclass(frozen=True)
class FrameCamera:
    """The camera of one frame, in scene units.

    Attributes
    ----------
    position, target : (3,) float
        Its centre, and the point it looks at (the plate stands
        `render.background_distance` behind it).
    up : (3,) float
        The image's up direction (any vector off the view axis; its part across it is used).
    fov : float
        Horizontal field of view, degrees.
    aperture : float
        Lens radius (0: a pinhole).
    focus_distance : float or None
        None: the target's distance.
    """

    position: tuple[float, ...]
    target: tuple[float, ...]
    up: tuple[float, ...]
    fov: float
    aperture: float = 0.0
    focus_distance: float | None = None

    def lens(self) -> tuple[float, float, float | None]:
        """(fov, aperture, focus_distance): what a zoom or a focus pull changes (a pinhole's
        focus is none: it has none to pull)."""
        return self.fov, self.aperture, self.focus_distance if self.aperture > 0 else None

    def axes(self) -> np.ndarray:
        """(3, 3) camera to world: the columns are its right, up and back (it looks along
        minus the third), as `Track.rotations`."""
        forward = np.subtract(self.target, self.position)
        forward = forward / np.linalg.norm(forward)
        right = np.cross(forward, self.up)
        right = right / np.linalg.norm(right)
        return np.column_stack([right, np.cross(right, forward), -forward])


def up_vector(position, target) -> list[float]:
    """The up direction for a look-at frame: +y, unless it looks (nearly) straight up or down,
    where +z serves instead."""
    view = np.subtract(target, position)
    return [0.0, 1.0, 0.0] if abs(view[1]) < 0.999 * np.linalg.norm(view) else [0.0, 0.0, 1.0]


def pixels_across(
    centers: np.ndarray, radii: np.ndarray, camera: FrameCamera, width: int
) -> np.ndarray:
    """On-screen diameter in pixels of spheres seen by the pinhole camera.

    Parameters
    ----------
    centers : (N, 3) float
    radii : (N,) float
    camera : FrameCamera
    width : int
        Image width: the field of view is horizontal.

    Returns
    -------
    diameters : (N,) float
        Infinite for a sphere at or behind the camera's plane.
    """
    position = np.asarray(camera.position, dtype=np.float64)
    forward = np.subtract(camera.target, position)
    forward = forward / np.linalg.norm(forward)
    depth = (centers - position) @ forward
    focal = width / (2.0 * np.tan(np.radians(camera.fov) / 2.0))
    return np.where(depth > 0, 2.0 * radii * focal / np.where(depth > 0, depth, 1.0), np.inf)


def default_camera(scene: Scene, bubbles_per_frame: list[Bubbles]) -> FrameCamera:
    """A camera that frames the region the bubbles cover over the frames, at the plate's aspect.

    It looks along -z at the centre of that region, from as far in front of the nearest bubble
    as the horizontal field of view needs to show the region with a tenth of its size to spare
    on each side (a crowd that fills a volume: the farther bubbles fit too); its target is as
    deep as the farthest bubble, so that the plate stands behind them all.
    """
    points = [b.control_points.reshape(-1, 2) for b in bubbles_per_frame if len(b)]
    if not points:
        return _placed(Camera(), scene)
    every = np.concatenate(points)
    low, high = every.min(axis=0), every.max(axis=0)
    center = (low + high) / 2
    half = (high - low) / 2 * 1.2 + 1e-9
    depths = np.concatenate([b.depths for b in bubbles_per_frame if len(b)])
    back, front = float(depths.min()), float(depths.max())
    width, height = scene.render.resolution
    tangent = np.tan(np.radians(DEFAULT_FOV) / 2)
    distance = max(half[0] / tangent, half[1] * width / height / tangent)
    target = (float(center[0]), float(center[1]), back)
    position = (target[0], target[1], front + float(distance))
    return FrameCamera(position, target, tuple(up_vector(position, target)), DEFAULT_FOV)


def frame_cameras(scene: Scene, frames) -> dict[int, FrameCamera]:
    """The scene's camera (``render.camera``, which must be given) at each of `frames`: where it
    stands and looks (still, by its `keys` or by its `track`), and its lens.

    Raises
    ------
    SceneError
        A track that cannot be read or lacks some of the shot's frames; a track without a
        distance to look at.
    """
    camera = scene.render.camera
    assert camera is not None, "a scene without a camera gets default_camera"
    frames = sorted(set(frames))
    if camera.track is not None:
        cameras = _tracked(scene, camera, frames)
    elif camera.keys:
        cameras = _keyed(scene, camera, frames)
    else:
        still = _placed(camera, scene)
        cameras = {frame: still for frame in frames}
    return cameras


def shot_lenses(cameras: Iterable[FrameCamera]) -> list[FrameCamera]:
    """One of `cameras` for each lens among them (`FrameCamera.lens`): more than one for a
    zoom or a focus pull."""
    lenses: dict[tuple, FrameCamera] = {}
    for camera in cameras:
        lenses.setdefault(camera.lens(), camera)
    return list(lenses.values())


def camera_at(scene: Scene, frame: int = 1) -> FrameCamera:
    """The scene's camera (``render.camera``, which must be given) at one frame."""
    return frame_cameras(scene, [frame])[frame]


def _placed(camera: Camera, scene: Scene) -> FrameCamera:
    """A camera standing still where the scene file places it."""
    fov = camera.lens_fov
    assert fov is not None, "a placed camera has a field of view"
    position, target = camera.placed_position, camera.placed_target
    return FrameCamera(
        position,
        target,
        tuple(up_vector(position, target)),
        fov,
        _lens_radius(camera, scene),
        camera.focus_distance,
    )


def _lens_radius(camera: Camera, scene: Scene, focal_length: float | None = None) -> float:
    """The lens radius in scene units: `aperture`, or from `f_stop` and the focal length (the
    scene's, else `focal_length` in mm)."""
    if camera.f_stop is None:
        return camera.aperture or 0.0
    focal = camera.focal_length if camera.focal_length is not None else focal_length
    if focal is None:
        raise _camera_error(scene, "f_stop", "needs a focal_length (the scene's or the track's)")
    return focal / 1000.0 / (2.0 * camera.f_stop) / scene.metres_per_unit


def _keyed(scene: Scene, camera: Camera, frames: list[int]) -> dict[int, FrameCamera]:
    """The camera through its keys: a natural cubic spline through each coordinate, held
    before the first key and after the last; the keys' focal lengths and focus distances,
    where they give them, by a monotone cubic (no zoom or focus past a key's)."""
    keys = camera.keys
    key_frames = np.array([key.frame for key in keys], dtype=np.float64)
    poses = np.array([[*key.position, *key.target, key.roll] for key in keys], dtype=np.float64)
    held = np.clip(np.asarray(frames, dtype=np.float64), key_frames[0], key_frames[-1])
    values = _through(key_frames, poses, held, CubicSpline, bc_type="natural")
    focal_lengths = focus_distances = None
    if keys[0].focal_length is not None:
        lengths = np.array([[key.focal_length] for key in keys], dtype=np.float64)
        focal_lengths = _through(key_frames, lengths, held, PchipInterpolator)[:, 0]
    if keys[0].focus_distance is not None:
        distances = np.array([[key.focus_distance] for key in keys], dtype=np.float64)
        focus_distances = _through(key_frames, distances, held, PchipInterpolator)[:, 0]
    cameras = {}
    for index, (frame, row) in enumerate(zip(frames, values, strict=True)):
        position, target = tuple(row[:3].tolist()), tuple(row[3:6].tolist())
        if math.dist(position, target) < 1e-5:
            raise _camera_error(
                scene, "keys", f"at frame {frame} the spline brings the camera onto its target"
            )
        up = _rolled(position, target, float(row[6]))
        if focal_lengths is None:
            fov, aperture = camera.lens_fov, _lens_radius(camera, scene)
        else:
            focal = float(focal_lengths[index])
            fov, aperture = camera.fov_of(focal), _lens_radius(camera, scene, focal)
        assert fov is not None, "keys take the scene's lens or their own"
        focus = camera.focus_distance
        if focus_distances is not None:
            focus = float(focus_distances[index])
        cameras[frame] = FrameCamera(position, target, up, fov, aperture, focus)
    return cameras


def _through(key_frames: np.ndarray, values: np.ndarray, at: np.ndarray, kind, **options):
    """(len(at), k) the (keys, k) `values` interpolated to frames `at` by `kind` (a scipy
    interpolator class); a single key's values held."""
    if len(key_frames) == 1:
        return np.repeat(values, len(at), axis=0)
    return kind(key_frames, values, **options)(at)


def _rolled(position, target, roll: float) -> tuple[float, ...]:
    """The up vector of a camera at `position` looking at `target`, turned by `roll` degrees
    about its view: its up (`up_vector`, across the view) towards its left."""
    up = np.asarray(up_vector(position, target), dtype=np.float64)
    if not roll:
        return tuple(up.tolist())
    forward = np.subtract(target, position)
    right = np.cross(forward, up)
    right /= np.linalg.norm(right)
    across = np.cross(right, forward)
    across /= np.linalg.norm(across)
    turn = math.radians(roll)
    return tuple((math.cos(turn) * across - math.sin(turn) * right).tolist())


def read_scene_track(scene: Scene) -> Track:
    """`render.camera.track` read for the shot's frames of the whole sequence.

    Raises
    ------
    SceneError
        Naming the file and its problem.
    """
    camera = scene.render.camera
    assert camera is not None and camera.track is not None
    path = scene.resolve_input(camera.track)
    shot = range(scene.shot_frame(1), scene.shot_frame(scene.frames.count) + 1)
    width, height = scene.render.resolution
    try:
        return read_track(path, shot, camera.track_rotation_order, width / height)
    except TrackError as error:
        raise _camera_error(scene, "track", f"{str(path)!r} {error}") from None


def _tracked(scene: Scene, camera: Camera, frames: list[int]) -> dict[int, FrameCamera]:
    """The matchmoved camera at `frames`, in scene units: its lens the scene's where the scene
    gives one, else the track's."""
    track = read_scene_track(scene)
    unit = camera.track_metres_per_unit or track.metres_per_unit or scene.metres_per_unit
    to_scene = unit / scene.metres_per_unit
    rows = [track.at(scene.shot_frame(frame)) for frame in frames]
    first_row = track.at(scene.shot_frame(1))
    distance = camera.focus_distance
    if distance is None and track.focus_distances is not None:
        distance = float(track.focus_distances[first_row]) * to_scene
    if distance is None:
        raise _camera_error(
            scene,
            "track",
            "gives no focus distance: give render.camera.focus_distance, the distance from the "
            "camera to the bubbles (the plate stands render.background_distance behind them)",
        )
    fov = camera.lens_fov
    if fov is None and track.fovs is None:
        fov = DEFAULT_FOV
    cameras = {}
    for frame, row in zip(frames, rows, strict=True):
        axes = track.rotations[row]
        position = track.positions[row] * to_scene
        target = position - axes[:, 2] * distance
        focal = None if track.focal_lengths is None else float(track.focal_lengths[row])
        aperture = _lens_radius(camera, scene, focal)
        scene_lens = camera.f_stop is not None or camera.aperture is not None
        if not scene_lens and track.f_stops is not None and focal is not None:
            stop = float(track.f_stops[row])
            aperture = focal / 1000.0 / (2.0 * stop) / scene.metres_per_unit
        focus = camera.focus_distance
        if focus is None and track.focus_distances is not None:
            focus = float(track.focus_distances[row]) * to_scene
        cameras[frame] = FrameCamera(
            tuple(position.tolist()),
            tuple(target.tolist()),
            tuple(axes[:, 1].tolist()),
            float(fov if fov is not None else track.fovs[row]),  # type: ignore[index]
            aperture,
            focus if focus is not None else distance,
        )
    return cameras


def _camera_error(scene: Scene, key: str, message: str) -> SceneError:
    return SceneError(
        message,
        source=scene.source_name,
        key=f"render.camera.{key}",
    )


def view_transform(reference: FrameCamera, camera: FrameCamera) -> tuple[np.ndarray, np.ndarray]:
    """The rigid motion that shows the world as `camera` sees it to a camera standing where
    `reference` does: (3, 3) rotation R and (3,) translation t, a point p going to R p + t.

    A sequence renders with one camera (its first frame's); each frame's bubbles, their motion
    and the environment are moved by this, which is the identity when the camera stands still.

    Examples
    --------
    >>> still = FrameCamera((0.0, 0.0, 5.0), (0.0, 0.0, 0.0), (0.0, 1.0, 0.0), 40.0)
    >>> moved = FrameCamera((1.0, 0.0, 5.0), (1.0, 0.0, 0.0), (0.0, 1.0, 0.0), 40.0)
    >>> rotation, translation = view_transform(still, moved)
    >>> (rotation @ [1.0, 0.0, 0.0] + translation).tolist()  # dead ahead of the moved camera
    [0.0, 0.0, 0.0]
    """
    rotation = reference.axes() @ camera.axes().T
    return rotation, np.asarray(reference.position, dtype=np.float64) - rotation @ camera.position


def pixel_cosines(tangent: float, width: int, height: int) -> np.ndarray:
    """(h, w) cosine between each pixel centre's ray and the viewing direction of a pinhole whose
    horizontal field of view is ``2 atan(tangent)``."""
    x = ((np.arange(width) + 0.5) / width * 2 - 1) * tangent
    y = ((np.arange(height) + 0.5) / height * 2 - 1) * tangent * height / width
    return 1.0 / np.sqrt(1.0 + x[None, :] ** 2 + y[:, None] ** 2)
