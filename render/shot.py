"""What a shot changes from frame to frame besides the bubbles: the plate (a plate sequence's
frame), the camera, and the light made from them.

A sequence renders with one Mitsuba camera, its first frame's (the reference). A moving camera's
frame is the world moved by `camera.view_transform` into that camera's view: the bubbles, their
motion across the shutter, the environment and the lights. The plate, the water and everything
else the renderer lays out from its camera stay as they are, so a moving camera compiles no new
kernel, and its motion during the shutter is in the bubbles' (the footprint, the streaks and
the motion vectors follow it). A lens that changes (a zoom, a focus pull) is the one camera's
own, set each frame, with the plate laid out anew for its view (`SequenceRenderer.set_lens`);
the renderer makes room for every lens of the shot (`shot_lenses`), whichever frames a run
renders.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from bubble_render.frames import has_frame_number
from bubble_render.render.camera import FrameCamera, shot_lenses, view_transform
from bubble_render.render.colour import convert
from bubble_render.render.images import Palette
from bubble_render.render.lighting import environment_pixels
from bubble_render.scene import (
    BUILTIN_BACKGROUND,
    DAYLIGHT_ENVIRONMENT,
    PLATE_ENVIRONMENT,
    Scene,
)
from bubble_render.sim.bubble_mesh import BubbleMesh
from bubble_render.sim.trajectory import FrameMotion

__all__ = [
    "FrameInputs",
    "Shot",
    "View",
    "canvas_scene",
    "meshes_in_view",
    "motion_in_view",
    "widened",
]

#: a rigid motion: (3, 3) rotation R and (3,) translation t, a point p going to R p + t
View = tuple[np.ndarray, np.ndarray]


@dataclass(frozen=True)
class FrameInputs:
    """What one frame renders with besides its bubbles.

    Attributes
    ----------
    plate : (h, w, 3) float32
        The frame's plate, linear, in the working colour space, the canvas' size (its edge
        repeated into the overscan; laid out undistorted with `output.distortion`).
    sky : (h', w', 3) float32 or None
        The frame's environment in the working colour space; None where it is the sequence's.
    view : View or None
        The world as the reference camera shows this frame's (`camera.view_transform`); None
        where this frame's camera is the reference.
    filmed : (h, w, 3) float32 or None
        With `output.distortion`, the plate as filmed (`Shot.filmed_plate`); else None.
    shown : (h - 2 overscan, w - 2 overscan, 3) float32 or None
        The plate's frame (the canvas less its overscan) through the PNG's display transform,
        made from the plate's few colours (`images.Palette`: an 8-bit plate file at the
        render's size) so that the PNG encodes only the bubbles' pixels; None where the PNG
        encodes the plate itself.
    """

    plate: np.ndarray
    sky: np.ndarray | None
    view: View | None
    filmed: np.ndarray | None = None
    shown: np.ndarray | None = None


class Shot:
    """A scene's frames as the renderer takes them: each one's plate, light and view.

    Parameters
    ----------
    scene : Scene
    cameras : dict of int to FrameCamera
        The camera of every frame rendered and of the frames beside them (their motion), frame
        1's among them (the reference: what a run renders never changes it).
    lenses : list of FrameCamera, optional
        One camera for each lens of the whole shot (`shot_lenses`); `cameras`' by default.
    """

    def __init__(
        self,
        scene: Scene,
        cameras: dict[int, FrameCamera],
        lenses: list[FrameCamera] | None = None,
    ):
        self.scene = scene
        #: the scene as it renders: `render.resolution` widened by the overscan
        self.canvas = canvas_scene(scene)
        #: each frame's camera as the plate was filmed with it, and as it renders (its field
        #: of view widened by the overscan)
        self._plate_cameras = cameras
        self.cameras = {frame: widened(camera, scene) for frame, camera in cameras.items()}
        #: one camera for each lens the renderer makes room for, widened as `cameras`
        self.lenses = [widened(camera, scene) for camera in shot_lenses(lenses or cameras.values())]
        self.reference = self.cameras[1] if 1 in cameras else self.cameras[min(cameras)]
        background = scene.render.background
        #: each frame has a plate file of its own
        self.plate_sequence = has_frame_number(background)
        self.moving = any(camera != self.reference for camera in self.cameras.values())
        image = scene.environment_image
        #: the environment is made from the plate or laid out from the camera's view
        self._light_follows = image == PLATE_ENVIRONMENT or (
            image == DAYLIGHT_ENVIRONMENT and background != BUILTIN_BACKGROUND
        )
        self._still_plate: np.ndarray | None = None
        self._filmed_still: np.ndarray | None = None  # `filmed_plate` of a still plate
        #: the obstacles' triangles (`world.obstacles`), held out of the element; None without
        self._obstacles: np.ndarray | None = None
        if scene.world.obstacles:
            from bubble_render.sim.simulate import scene_obstacles

            obstacles = scene_obstacles(scene)
            self._obstacles = None if obstacles is None else obstacles.triangles
        self._holdouts: dict[FrameCamera, np.ndarray] = {}
        # made once, here: the mesher's thread and the renderer's both ask for them
        self._distortion_source = self._source_map()
        self._plate_map = self._laid_out(self._distortion_source)

    @property
    def changes(self) -> bool:
        """Whether any frame renders with other inputs than the first one rendered."""
        return self.plate_sequence or self.moving

    def first(self, frame: int) -> tuple[np.ndarray, np.ndarray]:
        """The plate (the canvas' size) and the environment, both linear in the working colour
        space, that the renderer is made with: `frame`'s (the first one a run renders)."""
        plate = self._linear_plate(frame)
        return self._canvas_plate(plate), self._sky(plate, frame)

    def inputs(self, frame: int) -> FrameInputs:
        """`frame`'s plate, and its environment and view where they change; the plate's PNG
        encoding where its palette gives it (`FrameInputs.shown`)."""
        plate, palette = self._plate_and_palette(frame)
        sky = None
        if self._light_follows and self.changes:
            sky = self._sky(plate, frame)
        filmed = None
        if self._distortion_source is not None:
            filmed = self._working(plate)
        shown = None
        transform, output = self.scene.display_transform, self.scene.output
        composited = "png" in output.formats and not output.png_alpha  # the PNG shows the plate
        if palette is not None and transform is not None and composited and self._plate_map is None:
            display, view = transform
            shown = palette.through(display, view or "", output.colorspace).image()
        return FrameInputs(self._canvas_plate(plate), sky, self.view(frame), filmed, shown)

    def holdout(self, frame: int) -> np.ndarray | None:
        """(h, w) the camera depth of the nearest obstacle at each pixel of `frame`'s canvas
        (`holdout.obstacle_depths`; inf where none), one map a camera; None without obstacles."""
        if self._obstacles is None:
            return None
        from bubble_render.render.holdout import obstacle_depths

        camera = self.cameras[frame]
        if camera not in self._holdouts:
            if self._holdouts:  # a moving camera's: the last frame's map alone is kept
                self._holdouts.clear()
            width, height = self.canvas.render.resolution
            self._holdouts[camera] = obstacle_depths(self._obstacles, camera, width, height)
        return self._holdouts[camera]

    def filmed_plate(self, frame: int) -> np.ndarray:
        """(h, w, 3) `frame`'s plate as filmed, linear in the working colour space: what a
        distorted frame is composited over (a plate file with its lens' distortion and all; the
        built-in plate, which no lens filmed, as it is)."""
        if self._filmed_still is not None:
            return self._filmed_still
        filmed = self._working(self._linear_plate(frame))
        if not self.plate_sequence:
            self._filmed_still = filmed
        return filmed

    def distortion_source(self) -> np.ndarray | None:
        """The source map of `output.distortion` (`distortion`): for each pixel of the plate's
        frame, where in the canvas its light comes from; None without a distortion."""
        return self._distortion_source

    def _source_map(self) -> np.ndarray | None:
        """`distortion_source`, made from the scene."""
        from bubble_render.render.distortion import model_source_map, stmap_source_map
        from bubble_render.render.images import read_image

        distortion = self.scene.output.distortion
        if distortion is None:
            return None
        margin = self.scene.render.overscan
        if distortion.stmap is not None:
            stmap, _ = read_image(self.scene.resolve_input(distortion.stmap))
            return stmap_source_map(stmap, margin)
        width, height = self.scene.render.resolution
        fov = self._plate_cameras[1 if 1 in self._plate_cameras else min(self._plate_cameras)].fov
        return model_source_map(distortion.coefficients, width, height, fov, margin)

    def view(self, frame: int) -> View | None:
        """`frame`'s view (`FrameInputs.view`); None for the reference camera's own."""
        camera = self.cameras[frame]
        return None if camera == self.reference else view_transform(self.reference, camera)

    def _linear_plate(self, frame: int) -> np.ndarray:
        return self._plate_and_palette(frame)[0]

    def _plate_and_palette(self, frame: int) -> tuple[np.ndarray, Palette | None]:
        """`frame`'s linear plate, and its palette where a plate sequence's file gives one
        (`load_plate`; a still plate's PNG encoding is kept instead, `images.StillBackdrop`)."""
        from bubble_render.render.plate import load_plate, underwater_plate

        if self._still_plate is not None:
            return self._still_plate, None
        scene = self.scene
        width, height = scene.render.resolution
        transform = scene.display_transform
        palette = None
        if scene.render.background == BUILTIN_BACKGROUND:
            plate = underwater_plate(width, height, transform)
        else:
            framing = scene.render.background_framing
            path = scene.plate_file(frame)
            plate, palette = load_plate(
                path, width, height, framing.offset, framing.scale, transform
            )
        if not self.plate_sequence:
            self._still_plate = plate
            palette = None
        return plate, palette

    def _laid_out(self, source: np.ndarray | None) -> np.ndarray | None:
        """Where on the filmed plate each canvas pixel's light is, for the distortion's
        `source` map (`distortion.plate_map`): None without a distortion, or for the built-in
        plate, which no lens filmed."""
        from bubble_render.render.distortion import plate_map

        if source is None or self.scene.render.background == BUILTIN_BACKGROUND:
            return None
        width, height = self.canvas.render.resolution
        return plate_map(source, (height, width))

    def _canvas_plate(self, plate: np.ndarray) -> np.ndarray:
        """The plate in the working colour space, laid out undistorted with a distortion, its
        edge repeated into the overscan."""
        from bubble_render.render.distortion import distorted

        margin = self.scene.render.overscan
        working = self._working(plate)
        if self._plate_map is not None:
            return distorted(working, self._plate_map)
        if not margin:
            return working
        return np.pad(working, ((margin, margin), (margin, margin), (0, 0)), mode="edge")

    def _working(self, plate: np.ndarray) -> np.ndarray:
        """A linear Rec.709 `plate` in the working colour space."""
        return convert(plate, "rec709", self.scene.output.colorspace)

    def _sky(self, plate: np.ndarray, frame: int) -> np.ndarray:
        sky = environment_pixels(self.scene, plate, self._plate_cameras[frame])
        return convert(sky, "rec709", self.scene.output.colorspace)


def canvas_scene(scene: Scene) -> Scene:
    """`scene` as it renders: its resolution `Scene.canvas_size` (the overscan taken in)."""
    if not scene.render.overscan:
        return scene
    render = scene.render.model_copy(update={"resolution": scene.canvas_size, "overscan": 0})
    return scene.model_copy(update={"render": render})


def widened(camera: FrameCamera, scene: Scene) -> FrameCamera:
    """`camera` with its field of view widened to `scene`'s canvas (the overscan)."""
    if not scene.render.overscan:
        return camera
    wider = scene.canvas_size[0] / scene.render.resolution[0]
    tangent = math.tan(math.radians(camera.fov) / 2) * wider
    return replace(camera, fov=math.degrees(2 * math.atan(tangent)))


def meshes_in_view(meshes: list[BubbleMesh], view: View | None) -> list[BubbleMesh]:
    """`meshes` moved by `view` (vertices and normals); themselves for None."""
    if view is None:
        return meshes
    rotation, translation = view
    return [
        BubbleMesh(
            mesh.bubble_id,
            (mesh.vertices @ rotation.T + translation).astype(mesh.vertices.dtype),
            mesh.faces,
            (mesh.normals @ rotation.T).astype(mesh.normals.dtype),
        )
        for mesh in meshes
    ]


def motion_in_view(
    centres: np.ndarray,
    motion: FrameMotion,
    views: tuple[View | None, View | None, View | None],
) -> FrameMotion:
    """The motion of bubbles at (N, 3) `centres` (world, this frame) as the reference camera
    sees it: from where each was in the previous frame's view to where it is in this frame's,
    and on to the next's. `views` are the previous, this and the next frame's; a moving
    camera's own motion shows in every bubble's.

    Examples
    --------
    >>> still = FrameMotion(np.zeros((1, 3)), np.zeros((1, 3)))
    >>> panned = (np.eye(3), np.array([0.5, 0.0, 0.0]))  # the world half a unit to the right
    >>> motion_in_view(np.zeros((1, 3)), still, (None, None, panned)).forward.tolist()
    [[0.5, 0.0, 0.0]]
    """
    if all(view is None for view in views):
        return motion

    def seen(points: np.ndarray, view: View | None) -> np.ndarray:
        if view is None:
            return points
        rotation, translation = view
        return points @ rotation.T + translation

    before, here, after = views
    now = seen(centres, here)
    return FrameMotion(
        backward=now - seen(centres - motion.backward, before),
        forward=seen(centres + motion.forward, after) - now,
    )
