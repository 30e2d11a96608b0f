"""What a scene will cost: memory and work, estimated from the scene alone, before anything runs.

The constants are peak resident memory measured with ``/usr/bin/time -v bubble-render ...
--frames 24-27 --variant llvm_ad_rgb`` (Mitsuba 3.9, 2 cores, 24 GB), so that a scene that
cannot fit the machine is refused at once rather than after its simulation, and so that a
farm slot can be sized from it: within 20 % of what the shipped scenes use. The warnings
(`slow_geometry_warning`, `adaptive_sampling_warning`) say where a scene will cost more than
its settings suggest.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from bubble_render.scene import Scene

__all__ = [
    "Estimate",
    "Part",
    "estimate",
    "physical_memory",
    "size_text",
    "slow_geometry_warning",
]

#: Python, numpy, Mitsuba and LLVM loaded, and a scene set up: fitted with the pixels' bytes to
#: the default scene's peaks (538 MB at 640x360, 1436 MB at 1920x1080, frames 24-27)
RUNTIME_BYTES = 420_000_000
#: per pixel of the frame a run renders (film, layers, plate, the written images), and of a
#: second frame, which renders while the first is written: the default scene grows by 488 bytes
#: a pixel from 640x360 to 1920x1080 with both; one frame of scenes/realistic-lake.yaml at
#: 3840x2160 peaks at 4030 MB. The samples cost nothing of their own: each lane of the tracer
#: loops over its pixel's samples, its sums in registers
FRAME_PIXEL_BYTES, SECOND_FRAME_PIXEL_BYTES = 290, 200
#: per pixel more where the shutter is open, in the first frame and in the second: the longer
#: footprints' pixels and their states. scenes/realistic-lake.yaml (8 states) grows by 733
#: bytes a pixel from 640x360 to 1920x1080 (682 MB to 2030 MB, frames 20-23)
OPEN_SHUTTER_PIXEL_BYTES = 145, 100
#: per contour point of the simulation (states, B-spline fits, k-d tree, shapely, the record):
#: 10 000 bubbles peak at 401 MB at 90 points and at 1166 MB at 360 points (--stage sim)
POINT_BYTES = 290
#: per mesh triangle (vertices, normals, faces, pymeshlab's copy, Mitsuba's buffers grown by
#: powers of two and its BVH, the next frame's meshes built meanwhile): 1000 bubbles of the
#: default 3240 triangles peak at 1.27 GB, 4000 at 4.34 GB
TRIANGLE_BYTES = 320
#: `mesh.level_of_detail` keeps at least these rings and segments (`sim.mesh.level_of_detail`)
FEWEST_RINGS, FEWEST_SEGMENTS = 6, 8
#: seconds a triangle of the bubbles takes Mitsuba to rebuild its ray-tracing structure, which
#: it does whole, at Embree's high quality, whenever the bubbles move: 957 bubbles of 3240
#: triangles (3.1 million) take 1.81 s a frame (`benchmarks/crowds.py geometry`, 2 cores)
REBUILD_SECONDS_PER_TRIANGLE = 1.81 / 3_100_680
#: a frame's rebuild worth a word before the run
SLOW_REBUILD_SECONDS = 0.5


@dataclass(frozen=True)
class Part:
    """One part of a scene's memory: what it is, its bytes, and the scene key that sets it."""

    what: str
    bytes: int
    key: tuple[str, ...]
    advice: str


@dataclass(frozen=True)
class Estimate:
    """A scene's peak memory in parts, and the work of a frame in Monte Carlo samples."""

    parts: tuple[Part, ...]
    samples_per_call: int
    calls_per_frame: int

    @property
    def bytes(self) -> int:
        """Peak memory of the whole run, the runtime included."""
        return RUNTIME_BYTES + sum(part.bytes for part in self.parts)

    @property
    def largest(self) -> Part:
        """The part a refusal names, with its advice."""
        return max(self.parts, key=lambda part: part.bytes)

    @property
    def description(self) -> str:
        """One line, e.g. ``about 0.4 GB (frames ...); 14.7 million samples per call, 1 per
        frame``."""
        parts = ", ".join(f"{part.what}: {size_text(part.bytes)}" for part in self.parts)
        return (
            f"about {size_text(self.bytes)} ({parts}); {self.samples_per_call / 1e6:.1f} "
            f"million samples per call, {self.calls_per_frame} per frame"
        )


def estimate(scene: Scene, frames: int | None = None) -> Estimate:
    """The peak memory and the work of rendering `frames` of `scene` (all of them if not
    given: a run of more than one holds two at once), from its settings alone.

    Bubbles only ever merge or burst once released, so the bubbles the scene starts with and
    those its sources release are the most there will be (`sources.most_bubbles`).
    With `mesh.level_of_detail` each bubble may get as few as `FEWEST_RINGS` by
    `FEWEST_SEGMENTS`, and that lower bound is counted.
    """
    from bubble_render.sim.sources import most_bubbles  # it imports the scene, which this serves

    width, height = scene.canvas_size
    bubbles = most_bubbles(scene)
    points = scene.simulation.contour_points
    triangles, calls = _fewest_triangles(scene), _states(scene)
    parts = (
        Part(
            f"frames of {width}x{height} pixels",
            width * height * _pixel_bytes(calls > 1, frames or scene.frames.count),
            ("render", "resolution"),
            "lower render.resolution",
        ),
        Part(
            f"{bubbles} bubbles of {points} contour points",
            bubbles * points * POINT_BYTES,
            ("bubbles",),
            "use fewer bubbles or lower simulation.contour_points",
        ),
        Part(
            f"{bubbles} meshes of {triangles} triangles",
            # the JIT variants hold every sub-frame state's copy of them at once
            bubbles * triangles * calls * TRIANGLE_BYTES,
            ("mesh",),
            "lower mesh.profile_points and mesh.segments, or turn on mesh.level_of_detail",
        ),
    )
    samples = width * height * math.ceil(scene.render.spp / calls)
    return Estimate(parts, samples, calls)


def slow_geometry_warning(scene: Scene) -> str | None:
    """Why `scene`'s frames will take long to rebuild Mitsuba's ray-tracing structure: with
    `mesh.level_of_detail` off, the bubbles it starts with hold more triangles than Mitsuba
    rebuilds in `SLOW_REBUILD_SECONDS` (a frame rebuilds every sub-frame state's). None otherwise.
    A source's bubbles are left out: how many are alive at once depends on how soon they
    burst, which only the simulation tells."""
    from bubble_render.sim.sources import starting_bubbles  # it imports the scene

    if scene.mesh.level_of_detail:
        return None
    bubbles, triangles = starting_bubbles(scene), _fewest_triangles(scene)
    seconds = bubbles * triangles * _states(scene) * REBUILD_SECONDS_PER_TRIANGLE
    if seconds < SLOW_REBUILD_SECONDS:
        return None
    return (
        f"mesh.level_of_detail is off: {bubbles} bubbles of {triangles} triangles each take "
        f"Mitsuba about {seconds:.1f} s a frame (on 2 cores) to rebuild its ray-tracing "
        "structure; mesh.level_of_detail: true gives those small on screen fewer"
    )


def _pixel_bytes(open_shutter: bool, frames: int) -> int:
    """Bytes a pixel takes of the frames in memory at once: one, or two where the run renders
    more than one."""
    per_frame = [FRAME_PIXEL_BYTES, SECOND_FRAME_PIXEL_BYTES]
    if open_shutter:
        per_frame = [a + b for a, b in zip(per_frame, OPEN_SHUTTER_PIXEL_BYTES, strict=True)]
    return sum(per_frame[: 2 if frames > 1 else 1])


def _fewest_triangles(scene: Scene) -> int:
    """The fewest triangles a bubble's mesh can have: `mesh.level_of_detail` may give one as
    few as `FEWEST_RINGS` by `FEWEST_SEGMENTS`; without it, every mesh has them all."""
    rings, segments = scene.mesh.profile_points, scene.mesh.segments
    if scene.mesh.level_of_detail:
        rings, segments = min(rings, FEWEST_RINGS), min(segments, FEWEST_SEGMENTS)
    return 2 * rings * segments


def _states(scene: Scene) -> int:
    """The sub-frame states a frame renders: each a call in scalar_rgb (the JIT variants trace
    them all in one), and each its bubbles' triangles in the frame's rebuild of the geometry."""
    return scene.render.motion_blur.steps if scene.shutter > 0 else 1


def physical_memory() -> int | None:
    """This machine's physical memory in bytes, or None where the system does not say."""
    try:
        return os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (ValueError, OSError):
        return None


def size_text(size: float) -> str:
    """Bytes in decimal units, two significant figures at least: ``0.4 GB``, ``310 GB``.

    Examples
    --------
    >>> size_text(3.1e11), size_text(4.2e8), size_text(6.6e14)
    ('310 GB', '0.4 GB', '660 TB')
    """
    if size >= 1e13:
        return f"{size / 1e12:.0f} TB"
    return f"{size / 1e9:.0f} GB" if size >= 1e10 else f"{size / 1e9:.1f} GB"


def adaptive_sampling_warning(scene: Scene, variant: str) -> str | None:
    """Why `scene`'s ``render.noise`` does not apply in the JIT `variant`: a sub-frame state has
    fewer samples than adaptive sampling's fewest rounds, so it takes a fixed count. None where
    it applies, where the scene asks for a fixed count, and in scalar_rgb (where it never
    applies, as the scene key says)."""
    from bubble_render.render.integrator import FEWEST_ROUNDS, ROUND
    from bubble_render.render.shutter import shutter_times

    settings = scene.render
    if settings.noise is None or variant.startswith("scalar"):
        return None
    fewest = FEWEST_ROUNDS * ROUND
    states = len(shutter_times(scene.shutter, settings.motion_blur.steps))
    share = -(-settings.spp // states)  # as the renderer shares them, rounding up
    if share >= fewest:
        return None
    if states == 1:
        short = f"needs {fewest} or more samples a pixel, and render.spp is {settings.spp}"
    else:
        short = (
            f"needs {fewest} or more samples a pixel in each motion blur state, and render.spp "
            f"{settings.spp} over {states} states gives {share}"
        )
    return (
        f"render.noise is not used: adaptive sampling {short}; every pixel takes {share} "
        "(raise render.spp, or set render.noise to null)"
    )
