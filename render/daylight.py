"""Daylight under water: the sky and the sun seen through Snell's window, attenuated on the way
down, and the light the water scatters everywhere else.

The model, for an observer at `depth` metres below a flat surface (directions in the world's
frame, +y straight up):

- **Snell's window.** A direction at zenith angle ``t`` under water (``t`` below the critical
  angle, 48.6 degrees for n = 1.333) sees the sky at ``asin(n sin t)`` in air: the whole sky
  squeezed into a cone 97.2 degrees across. Its radiance is the sky's times the Fresnel
  transmittance of the surface and ``n^2`` (radiance entering a denser medium).
- **The sky** is the CIE clear sky (Kittler 1967, CIE standard sky 12): relative luminance
  ``(0.91 + 10 exp(-3 g) + 0.45 cos^2 g) (1 - exp(-0.32 / cos z))`` at zenith angle ``z`` and
  angle ``g`` from the sun, brightest around the sun and towards the horizon, of a clear sky's
  blue-white.
- **The sun** is refracted to its underwater direction (an elevation of 30 degrees in air is 40.5
  degrees from the zenith under water) and spread over `SUN_SPREAD_DEGREES`, as the glitter of
  a wavy surface spreads it; its irradiance is `SUN_TO_SKY` times the sky's on a level surface, as
  on a clear day, times the surface's transmittance.
- **The water above** attenuates each colour channel by ``exp(-K depth / cos t)`` along the
  refracted path, ``K`` the diffuse attenuation coefficient of the water type (Jerlov 1976,
  Table XXVII; `JERLOV_KD`) at each channel's dominant wavelength, or a user's own three.
- **Outside the window** only light the water scatters arrives: it falls from the window's edge
  towards the nadir by `EDGE_TO_NADIR` (measured radiance distributions fall smoothly by one to
  two orders of magnitude from the upper to the lower hemisphere: Tyler 1960; Mobley, "Light and
  Water", 1994, ch. 1 and 10), and the light from below makes an irradiance reflectance
  ``Eu / Ed`` of `REFLECTANCE` (ocean waters: a few per cent). Its colour is the daylight left at
  that depth over ``K`` (the water's colour: blue in oceanic water, green in coastal water); with
  a plate it is the plate's own colours instead, the window and the sun keeping theirs.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

__all__ = [
    "CHANNEL_WAVELENGTHS",
    "JERLOV_KD",
    "LUMINANCE",
    "WATER_INDEX",
    "Daylight",
    "critical_angle",
    "daylight_sky",
    "directions",
    "jerlov_attenuation",
    "refracted_zenith",
    "scattered_light",
    "sun_from_plate",
    "view_axes",
]

#: Rec.709 luminance weights of linear R, G, B
LUMINANCE = np.array([0.2126, 0.7152, 0.0722])
#: refractive index of water (fresh water, 20 C, visible light)
WATER_INDEX = 1.333
#: nanometres each Rec.709 channel stands for: the dominant wavelength of its primary
CHANNEL_WAVELENGTHS = (611.0, 549.0, 464.0)
#: Jerlov's diffuse attenuation coefficient of downwelling irradiance, per metre, as printed in
#: Jerlov, "Marine Optics" (1976), Table XXVII, at the wavelengths of `JERLOV_WAVELENGTHS`
JERLOV_WAVELENGTHS = (450.0, 475.0, 525.0, 550.0, 600.0, 625.0)
JERLOV_KD = {
    "I": (0.019, 0.018, 0.043, 0.063, 0.235, 0.305),
    "IA": (0.026, 0.025, 0.048, 0.067, 0.24, 0.31),
    "IB": (0.036, 0.033, 0.054, 0.072, 0.245, 0.315),
    "II": (0.068, 0.062, 0.076, 0.089, 0.26, 0.335),
    "III": (0.135, 0.116, 0.116, 0.12, 0.295, 0.375),
    "1C": (0.25, 0.17, 0.13, 0.12, 0.3, 0.37),
    "3C": (0.39, 0.29, 0.2, 0.19, 0.33, 0.4),
    "5C": (0.56, 0.43, 0.31, 0.3, 0.4, 0.48),
    "7C": (0.89, 0.71, 0.49, 0.46, 0.48, 0.54),
    "9C": (1.6, 1.23, 0.78, 0.63, 0.6, 0.65),
}
#: the sun's irradiance over the sky's on a level surface, a clear day's (direct over diffuse)
SUN_TO_SKY = 6.0
#: the angle, degrees, at which the sun's glow under a wavy surface falls to 1/e of its centre
SUN_SPREAD_DEGREES = 8.0
#: how much brighter the scattered light is at the window's edge than at the nadir
EDGE_TO_NADIR = 10.0
#: upwelling over downwelling irradiance
REFLECTANCE = 0.03
#: linear Rec.709 colour of the clear sky and of the sun above the surface
SKY_COLOUR = (0.62, 0.80, 1.0)
SUN_COLOUR = (1.0, 0.96, 0.90)


@dataclass(frozen=True)
class Daylight:
    """The daylight of a scene, in the world's frame (+y up).

    sun_elevation : float
        Degrees above the horizon, in air (0 to 90).
    sun_azimuth : float
        Degrees about +y from -z towards +x (0: the sun ahead of a camera looking along -z).
    depth : float
        Metres of water above the bubbles.
    attenuation : (3,) float
        Per metre, each channel (`jerlov_attenuation` of a water type).
    """

    sun_elevation: float
    sun_azimuth: float
    depth: float
    attenuation: tuple[float, float, float]


def jerlov_attenuation(water_type: str) -> tuple[float, float, float]:
    """A Jerlov water type's K per metre in red, green and blue: Table XXVII read linearly at
    `CHANNEL_WAVELENGTHS`.

    Examples
    --------
    >>> [round(k, 3) for k in jerlov_attenuation("IB")]
    [0.276, 0.071, 0.034]
    """
    table = JERLOV_KD[water_type]
    red, green, blue = (
        float(np.interp(wavelength, JERLOV_WAVELENGTHS, table))
        for wavelength in CHANNEL_WAVELENGTHS
    )
    return red, green, blue


def critical_angle(index: float = WATER_INDEX) -> float:
    """Half the angle of Snell's window, degrees.

    Examples
    --------
    >>> round(critical_angle(), 1)
    48.6
    """
    return float(np.degrees(np.arcsin(1.0 / index)))


def refracted_zenith(elevation: float, index: float = WATER_INDEX) -> float:
    """The zenith angle under water, degrees, of light from `elevation` degrees in air.

    Examples
    --------
    >>> round(refracted_zenith(30.0), 1)
    40.5
    """
    return float(np.degrees(np.arcsin(np.cos(np.radians(elevation)) / index)))


@functools.lru_cache(maxsize=4)
def directions(width: int, height: int) -> np.ndarray:
    """(height, width, 3) unit directions of an equirectangular map's texel centres, in Mitsuba's
    ``envmap`` layout: row 0 straight up (+y), ``u = atan2(x, -z) / 2 pi``. Read-only: one
    array a size, kept, as a plate sequence's light asks for it every frame."""
    theta = (np.arange(height) + 0.5) / height * np.pi
    phi = (np.arange(width) + 0.5) / width * 2 * np.pi
    theta, phi = np.meshgrid(theta, phi, indexing="ij")
    direction = np.stack(
        [np.sin(phi) * np.sin(theta), np.cos(theta), -np.cos(phi) * np.sin(theta)], axis=-1
    )
    direction.setflags(write=False)
    return direction


def view_axes(forward: np.ndarray, up: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A camera's unit right, up and forward directions from its viewing direction and an up
    vector (not parallel to it)."""
    forward = np.asarray(forward, dtype=np.float64) / np.linalg.norm(forward)
    right = np.cross(forward, up)
    right /= np.linalg.norm(right)
    return right, np.cross(right, forward), forward


def _sun_direction(light: Daylight, zenith: float) -> np.ndarray:
    """(3,) unit direction towards the sun at `zenith` degrees from +y, at the azimuth."""
    z, a = np.radians(zenith), np.radians(light.sun_azimuth)
    return np.array([np.sin(z) * np.sin(a), np.cos(z), -np.sin(z) * np.cos(a)])


def _fresnel_transmittance(cos_air: np.ndarray, index: float = WATER_INDEX) -> np.ndarray:
    """Unpolarised transmittance of a flat surface for light from air at cosine `cos_air`."""
    cos_air = np.clip(cos_air, 1e-6, 1.0)
    sin_water = np.sqrt(1.0 - cos_air**2) / index
    cos_water = np.sqrt(1.0 - sin_water**2)
    s = (cos_air - index * cos_water) / (cos_air + index * cos_water)
    p = (cos_water - index * cos_air) / (cos_water + index * cos_air)
    return 1.0 - (s**2 + p**2) / 2.0


def _clear_sky(cos_zenith: np.ndarray, cos_sun: np.ndarray) -> np.ndarray:
    """The CIE clear sky's luminance over its zenith's, for a sun at its zenith angle."""
    gamma = np.arccos(np.clip(cos_sun, -1.0, 1.0))
    indicatrix = 0.91 + 10.0 * np.exp(-3.0 * gamma) + 0.45 * cos_sun**2
    gradation = 1.0 - np.exp(-0.32 / np.clip(cos_zenith, 1e-3, 1.0))
    return indicatrix * gradation


def _solid_angles(width: int, height: int) -> np.ndarray:
    """(height, 1) solid angle of one texel of each row of an equirectangular map."""
    theta_edges = np.linspace(0.0, np.pi, height + 1)
    return (2 * np.pi / width * (np.cos(theta_edges[:-1]) - np.cos(theta_edges[1:])))[:, None]


def daylight_sky(light: Daylight, width: int = 1024, height: int = 512) -> np.ndarray:
    """The window and the sun under water, and nothing else: (height, width, 3) float32 linear
    radiance in Mitsuba's ``envmap`` layout, the sky's zenith radiance in air being 1."""
    direction = directions(width, height)
    cos_water = direction[..., 1]
    inside = cos_water > np.cos(np.radians(critical_angle()))
    sin_air = np.sqrt(np.clip(1.0 - cos_water**2, 0.0, 1.0)) * WATER_INDEX
    cos_air = np.sqrt(np.clip(1.0 - sin_air**2, 0.0, 1.0))
    # the direction in air above each texel: the same azimuth, the zenith angle refracted
    horizontal = direction * np.array([1.0, 0.0, 1.0])
    horizontal /= np.maximum(np.linalg.norm(horizontal, axis=-1, keepdims=True), 1e-12)
    in_air = horizontal * sin_air[..., None]
    in_air[..., 1] = cos_air
    sun_in_air = _sun_direction(light, 90.0 - light.sun_elevation)
    luminance = _clear_sky(cos_air, in_air @ sun_in_air) / _clear_sky(
        np.ones(1), np.array([sun_in_air[1]])
    )
    path = light.depth / np.clip(cos_water, 1e-3, 1.0)
    remaining = np.exp(-np.asarray(light.attenuation)[None, None, :] * path[..., None])
    window = (
        (luminance * _fresnel_transmittance(cos_air) * WATER_INDEX**2 * inside)[..., None]
        * np.asarray(SKY_COLOUR)
        * remaining
    )
    # the sun: its irradiance SUN_TO_SKY times the sky's on a level surface above the water
    cos_sun_air = np.sin(np.radians(light.sun_elevation))
    sky_irradiance = _sky_irradiance(light)
    sun_zenith = refracted_zenith(light.sun_elevation)
    sun = _sun_direction(light, sun_zenith)
    spread = np.radians(SUN_SPREAD_DEGREES)
    # a soft glow rather than a hard-edged disc: a glint's edge then crosses a pixel gradually
    # (less noise where part of a pixel sees it), as the glitter of a wavy surface fades out
    off_sun = np.arccos(np.clip(direction @ sun, -1.0, 1.0))
    disc = np.exp(-((off_sun / spread) ** 2)) * inside
    disc_solid_angle = float((disc * _solid_angles(width, height)).sum())
    cos_sun_water = np.cos(np.radians(sun_zenith))
    # irradiance on a plane facing the beam, through the surface: the beam widens on refraction
    # (its cross-section by cos_water / cos_air), which spreads the same power thinner
    beam = (
        SUN_TO_SKY
        * sky_irradiance
        / cos_sun_air
        * _fresnel_transmittance(np.array(cos_sun_air))
        * cos_sun_air
        / cos_sun_water
    )
    sun_remaining = np.exp(-np.asarray(light.attenuation) * light.depth / cos_sun_water)
    sun_radiance = beam / max(disc_solid_angle, 1e-12) * np.asarray(SUN_COLOUR) * sun_remaining
    return (window + disc[..., None] * sun_radiance).astype(np.float32)


def _sky_irradiance(light: Daylight, samples: int = 256) -> float:
    """The clear sky's irradiance on a level surface in air, zenith luminance 1."""
    direction = directions(2 * samples, samples)[: samples // 2]
    sun = _sun_direction(light, 90.0 - light.sun_elevation)
    cos_zenith = direction[..., 1]
    luminance = _clear_sky(cos_zenith, direction @ sun) / _clear_sky(np.ones(1), np.array([sun[1]]))
    solid = _solid_angles(2 * samples, samples)[: samples // 2]
    return float((luminance * cos_zenith * solid).sum())


def scattered_light(light: Daylight, window: np.ndarray) -> np.ndarray:
    """The light the water scatters, outside Snell's window, for the `window` of
    `daylight_sky`: (height, width, 3) float32, in the same layout, of the water's own colour
    (the daylight left at the depth over the attenuation).
    """
    height, width = window.shape[:2]
    direction = directions(width, height)
    cos_theta = direction[..., 1]
    edge = np.cos(np.radians(critical_angle()))
    # exp(k (cos + 1)): 1 at the nadir, EDGE_TO_NADIR at the window's edge
    k = np.log(EDGE_TO_NADIR) / (1.0 + edge)
    shape = np.where(cos_theta <= edge, np.exp(k * (cos_theta + 1.0)), 0.0)
    solid = _solid_angles(width, height)
    upper, lower = cos_theta > 0, cos_theta < 0
    downwelling = ((window * (cos_theta * upper)[..., None]) * solid[..., None]).sum(axis=(0, 1))
    # water that attenuates nothing in a channel scatters it as a mm-per-metre water would
    colour = downwelling / np.maximum(np.asarray(light.attenuation), 1e-3)
    colour = colour / max(float(np.mean(colour)), 1e-12)
    # Eu = R Ed, the scattered light's own share of Ed included: solve for its scale
    shape_down = float((shape * cos_theta * upper * solid).sum())
    shape_up = float((shape * -cos_theta * lower * solid).sum())
    total = float(downwelling.mean())
    scale = REFLECTANCE * total / max(shape_up - REFLECTANCE * shape_down, 1e-12)
    return (scale * shape[..., None] * colour).astype(np.float32)


def sun_from_plate(
    plate: np.ndarray, forward: np.ndarray, up: np.ndarray, tangent: float
) -> tuple[float | None, float | None]:
    """The sun's azimuth, degrees, towards the plate's brightest region (the centre of the blocks
    of a 32nd of the plate's width whose mean luminance is within a tenth of the brightest's),
    and its elevation in air where that region lies inside Snell's window (else None: light
    scattered there says nothing of it); both None for a black plate, which shows no sun.

    Parameters
    ----------
    plate : (h, w, 3) float
        The linear plate as the view shows it.
    forward, up : (3,) float
        The camera's viewing direction and up vector (world).
    tangent : float
        ``tan(fov / 2)``, horizontal.
    """
    rows, cols = plate.shape[:2]
    block = max(1, cols // 32)
    luminance = np.maximum(plate[..., :3], 0.0) @ LUMINANCE
    trimmed = luminance[: rows // block * block, : cols // block * block]
    blocks = trimmed.reshape(rows // block, block, cols // block, block).mean(axis=(1, 3))
    if not blocks.max() > 0:
        return None, None
    # the centre of the blocks within a tenth of the brightest, weighted by their luminance
    bright = np.where(blocks >= 0.9 * blocks.max(), blocks, 0.0)
    block_rows, block_cols = np.indices(blocks.shape)
    row = float((bright * block_rows).sum() / bright.sum())
    col = float((bright * block_cols).sum() / bright.sum())
    x = ((col + 0.5) * block / cols) * 2.0 - 1.0
    y = 1.0 - ((row + 0.5) * block / rows) * 2.0
    right, upward, forward = view_axes(forward, up)
    ray = forward + x * tangent * right + y * tangent * rows / cols * upward
    ray /= np.linalg.norm(ray)
    azimuth = float(np.degrees(np.arctan2(ray[0], -ray[2])))
    zenith = float(np.degrees(np.arccos(np.clip(ray[1], -1.0, 1.0))))
    if zenith >= critical_angle():
        return azimuth, None
    in_air = np.degrees(np.arcsin(min(1.0, WATER_INDEX * np.sin(np.radians(zenith)))))
    return azimuth, float(90.0 - in_air)
