"""3D bubbles: each contour revolved about its own axis, cleaned with pymeshlab, written as PLY.

The simulation plane is ``z = 0`` of the 3D scene (x right, y up). A contour that is not
symmetric about its axis is revolved as two profiles: the axis splits it at its two poles into
halves ``a`` and ``b``; at the angle ``phi`` about the axis, each ring blends them as
``w = (1 + cos phi) / 2``, ``r = w r_a + (1 - w) r_b`` (and the same for the axial position), so the
surface is closed and smooth and its section in the simulation plane is the contour itself.
"""

from __future__ import annotations

import functools
import time
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
import pymeshlab

from bubble_render.errors import MeshError
from bubble_render.sim import bspline, contour, quality, revolution
from bubble_render.sim.bubble_mesh import BubbleMesh
from bubble_render.sim.bubbles import VERTICAL, Bubbles

__all__ = [
    "build_meshes",
    "clean",
    "level_of_detail",
    "restore_volume",
    "revolve",
    "star_surface",
]

#: dense curve samples per contour span used to place the profile rings
PROFILE_OVERSAMPLE = 8


class Surface(NamedTuple):
    """A closed triangle surface as built, before its clean-up."""

    vertices: np.ndarray  # (v, 3) float64
    faces: np.ndarray  # (f, 3) int64, outward
    embedded: bool  # whether its construction rules out that it crosses itself


class Cleaned(NamedTuple):
    """A surface after pymeshlab's clean-up and smoothing."""

    vertices: np.ndarray  # (v, 3) float64
    faces: np.ndarray  # (f, 3) int64, outward
    normals: np.ndarray  # (v, 3) float64, unit, outward


def revolve(
    curve: np.ndarray, center: np.ndarray, axis: np.ndarray, profile_points: int, segments: int
) -> Surface:
    """Closed surface of revolution of a contour.

    Parameters
    ----------
    curve : (m, 2) float
        Densely sampled closed contour, counter-clockwise.
    center : (2,) float
        A point of the axis (the contour's centroid).
    axis : (2,) float
        Unit direction of the axis in the simulation plane.
    profile_points : int
        Rings between the two poles.
    segments : int
        Vertices per ring.

    Returns
    -------
    vertices : (profile_points * segments + 2, 3) float64
    faces : (2 * profile_points * segments, 3) int64
        Outward.
    embedded : bool
        True when both profiles advance along the axis and stay off it: then every meridian is
        a graph over the axis in its own half-plane, and the surface cannot cross itself.
    """
    across = np.array([-axis[1], axis[0]])
    half_a, half_b = revolution.split_at_poles(curve, center, axis)
    t = np.arange(1, profile_points + 1) / (profile_points + 1)
    ring_a, ring_b = revolution.along_profile(half_a, t), revolution.along_profile(half_b, t)
    s_a, s_b = (ring_a - center) @ axis, (ring_b - center) @ axis
    r_a, r_b = (ring_a - center) @ across, -((ring_b - center) @ across)
    phi = 2.0 * np.pi * np.arange(segments) / segments
    w = 0.5 * (1.0 + np.cos(phi))
    s = np.outer(s_a, w) + np.outer(s_b, 1.0 - w)
    r = np.outer(r_a, w) + np.outer(r_b, 1.0 - w)
    axis3 = np.array([axis[0], axis[1], 0.0])
    across3 = np.array([across[0], across[1], 0.0])
    center3 = np.array([center[0], center[1], 0.0])
    rings = (
        center3
        + s[..., None] * axis3
        + (r * np.cos(phi))[..., None] * across3
        + (r * np.sin(phi))[..., None] * np.array([0.0, 0.0, 1.0])
    )
    poles = center3 + np.outer(
        [half_a[0] @ axis - center @ axis, half_a[-1] @ axis - center @ axis], axis3
    )
    vertices = np.vstack([poles[:1], rings.reshape(-1, 3), poles[1:]])
    faces = _sphere_topology(profile_points, segments)
    if quality.signed_volume(vertices, faces) < 0:
        faces = faces[:, ::-1]
    poles_s = [half_a[0] @ axis - center @ axis, half_a[-1] @ axis - center @ axis]
    profile_a, profile_b = np.r_[poles_s[0], s_a, poles_s[1]], np.r_[poles_s[0], s_b, poles_s[1]]
    embedded = bool(
        (np.diff(profile_a) > 0).all()
        and (np.diff(profile_b) > 0).all()
        and (r_a > 0).all()
        and (r_b > 0).all()
    )
    return Surface(vertices, faces, embedded)


#: harmonics of the in-plane radius kept by `star_surface`: a smooth, round-ish envelope
STAR_HARMONICS = 4


def star_surface(
    curve: np.ndarray, center: np.ndarray, profile_points: int, segments: int
) -> Surface:
    """A closed surface for a contour no axis can revolve cleanly (a long chain, a C shape).

    The contour's outer radius about its centroid, ``rho(theta)`` (the farthest crossing of each
    ray), is low-passed to `STAR_HARMONICS` harmonics; the surface is the star-shaped
    ``C + R u(theta, alpha)`` over latitudes ``alpha`` out of the simulation plane, with
    ``R = rho(theta) cos^2 alpha + mean(rho) sin^2 alpha`` so that both poles are single points.
    It cannot cross itself (its radius is positive in every direction), and a circle gives a
    sphere. The larger of the two counts goes
    round the simulation plane, where the shape is.

    Parameters and returns as `revolve`, with as many vertices and faces.
    """
    latitudes, segments = sorted((profile_points, segments))
    offsets = curve - center
    edges = np.roll(offsets, -1, axis=0) - offsets
    samples = 256
    theta = 2.0 * np.pi * np.arange(samples) / samples
    rays = np.stack([np.cos(theta), np.sin(theta)], axis=-1)
    # ray t d meets edge p + s e at t = cross(p, e) / cross(d, e), s = cross(p, d) / cross(d, e)
    denominator = rays[:, None, 0] * edges[None, :, 1] - rays[:, None, 1] * edges[None, :, 0]
    safe = np.where(np.abs(denominator) > 1e-300, denominator, np.inf)
    t = (offsets[None, :, 0] * edges[None, :, 1] - offsets[None, :, 1] * edges[None, :, 0]) / safe
    s = (offsets[None, :, 0] * rays[:, None, 1] - offsets[None, :, 1] * rays[:, None, 0]) / safe
    hit = (s >= 0) & (s <= 1) & (t > 0)
    rho = np.where(hit, t, 0.0).max(axis=1)
    spectrum = np.fft.rfft(rho)
    spectrum[STAR_HARMONICS + 1 :] = 0
    rho = np.fft.irfft(spectrum, n=samples)
    mean = float(rho.mean())
    rho = np.maximum(rho, 0.35 * mean)
    angle = 2.0 * np.pi * np.arange(segments) / segments
    rho_k = np.interp(angle, np.append(theta, 2 * np.pi), np.append(rho, rho[0]))
    alpha = -np.pi / 2 + np.pi * np.arange(1, latitudes + 1) / (latitudes + 1)
    cos_a, sin_a = np.cos(alpha)[:, None], np.sin(alpha)[:, None]
    radius = rho_k[None, :] * cos_a**2 + mean * sin_a**2
    center3 = np.array([center[0], center[1], 0.0])
    rings = center3 + np.stack(
        [
            radius * cos_a * np.cos(angle),
            radius * cos_a * np.sin(angle),
            radius * sin_a + 0 * angle,
        ],
        axis=-1,
    )
    poles = center3 + np.array([[0.0, 0.0, -mean], [0.0, 0.0, mean]])
    vertices = np.vstack([poles[:1], rings.reshape(-1, 3), poles[1:]])
    faces = _sphere_topology(latitudes, segments)
    if quality.signed_volume(vertices, faces) < 0:
        faces = faces[:, ::-1]
    return Surface(vertices, faces, True)


def _sphere_topology(rings: int, segments: int) -> np.ndarray:
    """Faces of a UV sphere: pole 0, ``rings x segments`` ring vertices, then the last pole."""
    k = np.arange(segments)
    k1 = (k + 1) % segments
    last = rings * segments + 1
    cap_start = np.stack([np.zeros(segments, int), 1 + k1, 1 + k], axis=1)
    ring = np.arange(rings - 1)[:, None] * segments + 1
    a, b = ring + k, ring + k1
    c, d = a + segments, b + segments
    quads = np.concatenate(
        [np.stack([a, c, d], -1).reshape(-1, 3), np.stack([a, d, b], -1).reshape(-1, 3)]
    )
    top = (rings - 1) * segments + 1
    cap_end = np.stack([np.full(segments, last), top + k, top + k1], axis=1)
    return np.concatenate([cap_start, quads, cap_end])


#: on-screen diameter (pixels) from which a bubble gets the full mesh resolution
LOD_FULL_PIXELS = 64.0
#: under this many pixels across, a bubble's mesh is `LOD_TINY` (profile points, segments)
LOD_TINY_PIXELS, LOD_TINY = 3.0, (4, 6)
#: Taubin smoothing (lambda, mu, steps): smooths without the shrinking of plain Laplacian steps
TAUBIN = (0.5, -0.53, 3)


def clean(vertices: np.ndarray, faces: np.ndarray) -> Cleaned:
    """pymeshlab's clean-up and smoothing of one revolved surface.

    Merges close vertices, removes duplicate and degenerate faces and unreferenced vertices,
    orients the faces coherently, smooths with Taubin's volume-preserving filter, and computes
    angle-weighted vertex normals.

    Returns
    -------
    vertices : (v, 3) float64
    faces : (f, 3) int64
        Outward.
    normals : (v, 3) float64
    """
    meshes = pymeshlab.MeshSet()
    meshes.add_mesh(pymeshlab.Mesh(vertex_matrix=vertices, face_matrix=faces))
    meshes.meshing_merge_close_vertices(threshold=pymeshlab.PercentageValue(1e-4))
    meshes.meshing_remove_duplicate_faces()
    meshes.meshing_remove_null_faces()
    meshes.meshing_remove_unreferenced_vertices()
    meshes.meshing_re_orient_faces_coherently()
    lambda_, mu, steps = TAUBIN
    meshes.apply_coord_taubin_smoothing(lambda_=lambda_, mu=mu, stepsmoothnum=steps)
    meshes.compute_normal_per_vertex(weightmode="By Angle")
    mesh = meshes.current_mesh()
    vertices, faces = mesh.vertex_matrix(), mesh.face_matrix()
    normals = mesh.vertex_normal_matrix()
    if quality.signed_volume(vertices, faces) < 0:
        faces, normals = faces[:, ::-1], -normals
    normals = normals / np.linalg.norm(normals, axis=1, keepdims=True)
    return Cleaned(vertices, faces, normals)


def restore_volume(
    vertices: np.ndarray, faces: np.ndarray, center: np.ndarray, volume: float
) -> np.ndarray:
    """The vertices scaled about `center` so that the mesh encloses exactly `volume`."""
    scale = np.cbrt(volume / quality.signed_volume(vertices, faces))
    return contour.scaled_about(vertices, center, scale)


def level_of_detail(diameter_pixels: float, profile_points: int, segments: int) -> tuple[int, int]:
    """Mesh resolution for a bubble `diameter_pixels` across on screen.

    Full resolution from `LOD_FULL_PIXELS` up; below, both counts shrink in proportion, to no
    fewer than 6 profile points and 8 segments; a bubble under `LOD_TINY_PIXELS` across, which
    no pixel sees the facets of, gets `LOD_TINY` (a crowd's far bubbles: half the triangles).
    """
    if diameter_pixels < LOD_TINY_PIXELS:
        return min(profile_points, LOD_TINY[0]), min(segments, LOD_TINY[1])
    share = min(1.0, diameter_pixels / LOD_FULL_PIXELS)
    return max(6, min(profile_points, round(profile_points * share))), max(
        8, min(segments, round(segments * share))
    )


class Finished(NamedTuple):
    """A surface cleaned and scaled to its volume, with what its checks found."""

    vertices: np.ndarray  # (v, 3) float64
    faces: np.ndarray  # (f, 3) int64, outward
    normals: np.ndarray  # (v, 3) float64, unit, outward
    defects: list[str]  # `quality.defects`: empty when sound
    roughness: float  # the largest angle between adjacent faces, degrees


def _finished(surface: Surface, center: np.ndarray, volume: float) -> Finished:
    """`surface` cleaned, volume-restored and checked."""
    cleaned = clean(surface.vertices, surface.faces)
    vertices = restore_volume(cleaned.vertices, cleaned.faces, center, volume)
    found = quality.defects(vertices, cleaned.faces, volume, surface.embedded)
    roughness = quality.max_dihedral_degrees(vertices, cleaned.faces)
    return Finished(vertices, cleaned.faces, cleaned.normals, found, roughness)


@dataclass
class _Cached:
    """A bubble's last mesh, about its centre, and the shape it was built from."""

    offsets: np.ndarray  # (n, 2) control points minus the centroid
    axis: np.ndarray
    volume: float
    resolution: tuple[int, int]
    vertices: np.ndarray  # (v, 3) float64, about the centre
    faces: np.ndarray
    normals: np.ndarray

    def fits(self, offsets, axis, volume, resolution) -> bool:
        return (
            resolution == self.resolution
            and volume == self.volume
            and np.array_equal(axis, self.axis)
            and np.array_equal(offsets, self.offsets)
        )


def build_meshes(
    bubbles: Bubbles,
    profile_points: int,
    segments: int,
    timings: dict[str, float] | None = None,
    resolutions: list[tuple[int, int]] | None = None,
    cache: dict[int, _Cached] | None = None,
) -> list[BubbleMesh]:
    """The cleaned, checked mesh of every bubble of one step, in id order.

    Each mesh encloses exactly its bubble's volume (`Bubbles.volumes`) after smoothing and has
    none of `quality.defects`. A contour that its axis does not revolve cleanly (a defect, or an
    angle between adjacent faces over `quality.TOLERANCES`) also gets `star_surface`, and the
    smoother sound one of the two is kept.

    Parameters
    ----------
    bubbles : Bubbles
    profile_points, segments : int
        The resolution, unless `resolutions` gives one per bubble (level of detail).
    timings : dict, optional
        Gathers the wall seconds spent building (revolve, clean, checks).
    cache : dict, optional
        Kept by the caller from frame to frame: a bubble whose shape has not changed since
        (only moved, as a settled circle does) reuses its mesh, moved, since every step of the
        construction commutes with a translation. The meshes are the same with it or without.

    Raises
    ------
    MeshError
        When a contour encloses no area or a mesh fails a check, naming the bubble and what
        is wrong.
    """
    start = time.perf_counter()
    resolutions = resolutions or [(profile_points, segments)] * len(bubbles)
    # no surface can close over a contour that encloses no area (and it has no centroid); the
    # negated test also catches a contour shrunk to a point, whose circularity is NaN
    flat = ~(contour.circularity(bubbles.control_points) > FLAT_CIRCULARITY)
    if flat.any():
        bubble_id = int(bubbles.ids[np.argmax(flat)])
        raise MeshError(f"bubble {bubble_id}: its contour encloses no area (flat or inside out)")
    centers = contour.centroid(bubbles.control_points)
    # A mesh is a function of its shape rounded (to 2^-24 of its size, far below the mesh's
    # own error): a bubble that only moved meets its shape again bit for bit and reuses its
    # mesh, which a fresh build would give bit for bit too, whichever frame a run starts at.
    shapes = _rounded(bubbles.control_points - centers[:, None, :])
    volumes = bubbles.volumes.astype(np.float32).astype(np.float64)
    fresh: dict[int, _Cached] = {}
    meshes = []
    for index, bubble_id in enumerate(bubbles.ids.tolist()):
        offsets = shapes[index]
        shape = (offsets, bubbles.axes[index], float(volumes[index]), resolutions[index])
        entry = cache.get(bubble_id) if cache is not None else None
        if entry is None or not entry.fits(*shape):
            if _round(offsets):  # most bubbles of a crowd: a sphere, built once a resolution
                vertices, faces, normals = _unit_sphere(*resolutions[index])
                scale = np.cbrt(shape[2] / UNIT_SPHERE_VOLUME)
                built = (vertices * scale, faces, normals)
            else:
                curve = bspline.dense(offsets[None], PROFILE_OVERSAMPLE)[0]
                built = _bubble_mesh(bubble_id, curve, *shape[1:])
            entry = _Cached(offsets, *shape[1:], *built)
        fresh[bubble_id] = entry
        position = np.array([*centers[index], bubbles.depths[index]])
        meshes.append(
            BubbleMesh(
                bubble_id,
                (entry.vertices + position).astype(np.float32),
                entry.faces.astype(np.int32),
                entry.normals.astype(np.float32),
            )
        )
    if cache is not None:
        cache.clear()
        cache.update(fresh)
    if timings is not None:
        timings["build"] = timings.get("build", 0.0) + time.perf_counter() - start
    return meshes


#: the volume of the sphere of radius 1
UNIT_SPHERE_VOLUME = 4.0 / 3.0 * np.pi
#: a contour is a circle when its points' distances from its centre agree to this share (a
#: circle that only moves stays one to 1e-12; the shape's rounding adds 1e-7)
ROUND_TOLERANCE = 1e-6
#: circularity (``4 pi A / P^2``) at or under which a contour encloses no area worth a mesh
FLAT_CIRCULARITY = 1e-6
#: points of the circle the sphere templates are revolved from
_TEMPLATE_POINTS = 256


def _round(offsets: np.ndarray) -> bool:
    """Whether a contour's (n, 2) `offsets` from its centre lie on a circle."""
    distances = np.hypot(offsets[:, 0], offsets[:, 1])
    return bool(np.ptp(distances) <= ROUND_TOLERANCE * distances.max())


@functools.cache
def _unit_sphere(profile_points: int, segments: int):
    """The finished mesh of a round bubble of radius 1 (volume `UNIT_SPHERE_VOLUME` exactly) at
    a resolution: vertices, faces, normals. Every round bubble of that resolution is it, scaled
    to its volume, so a crowd's bubbles cost one mesh, not one each."""
    circle = contour.circle(np.zeros((1, 2)), np.ones(1), _TEMPLATE_POINTS)
    curve = bspline.dense(circle, PROFILE_OVERSAMPLE)[0]
    return _bubble_mesh(-1, curve, VERTICAL, UNIT_SPHERE_VOLUME, (profile_points, segments))


def _rounded(offsets: np.ndarray) -> np.ndarray:
    """(N, n, 2) `offsets` rounded to multiples of 2^-24 of the power of two above each
    bubble's largest."""
    largest = np.abs(offsets).max(axis=(1, 2), keepdims=True)
    quantum = 2.0 ** (np.ceil(np.log2(np.maximum(largest, 1e-300))) - 24)
    return np.round(offsets / quantum) * quantum


def _bubble_mesh(bubble_id, curve, axis, volume, resolution):
    """One bubble's finished mesh about its centre (the origin): vertices, faces, normals."""
    origin = np.zeros(2)
    bound = quality.TOLERANCES.dihedral_degrees
    results = [_finished(revolve(curve, origin, axis, *resolution), np.zeros(3), volume)]
    if results[0].defects or results[0].roughness > bound:
        # its axis does not revolve this contour cleanly: try the star-shaped surface
        star = star_surface(curve, origin, *resolution)
        results.append(_finished(star, np.zeros(3), volume))
    sound = [result for result in results if not result.defects]
    if not sound:
        raise MeshError(f"bubble {bubble_id}: its mesh is {', '.join(results[0].defects)}")
    best = min(sound, key=lambda result: result.roughness)
    return best.vertices, best.faces, best.normals
