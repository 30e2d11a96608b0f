"""Make the obstacles and plates of the two showcases of a world the bubbles rise in:
``scenes/leak-overhang.yaml`` (a gas leak under a rock overhang) and ``scenes/diver-mask.yaml``
(a diver's exhale under the edge of a mask, in a current).

Run by hand from the repository root: ``.venv/bin/python docs/make_obstacle_shots.py``. Pure
numpy with fixed numbers, so it makes the same pixels everywhere (the JPEG's bytes as the
encoder there writes them). Each shot's obstacle is a
tilted slab, written as a closed OBJ mesh (``scenes/obstacles/NAME.obj``, metres), and its
plate (``scenes/plates/NAME.jpg``, 8-bit sRGB) is that very slab and the water behind it as the
scene's own camera films them, ray-cast at the pixel centres: the obstacle the simulation
stops the bubbles against is where the plate shows it, and the renderer holds out the bubbles
behind it pixel for pixel. The plates and meshes are dedicated to the public domain (CC0 1.0),
as the other generated plates are.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import OpenImageIO as oiio

ROOT = Path(__file__).resolve().parents[1]
WIDTH, HEIGHT = 640, 360
#: the 12 triangles of a box whose 8 corners run x, then y, then z slowest to fastest,
#: counter-clockwise seen from outside
BOX_FACES = np.array([
    (0, 1, 3), (0, 3, 2), (4, 6, 7), (4, 7, 5), (0, 4, 5), (0, 5, 1),
    (2, 3, 7), (2, 7, 6), (0, 2, 6), (0, 6, 4), (1, 5, 7), (1, 7, 3),
])  # fmt: skip


@dataclass(frozen=True)
class Shot:
    """A slab: its centre, its length along its slope, thickness and extent in depth (metres),
    tilted `tilt` degrees about the depth axis (rising to +x), in front of water of two
    colours; filmed by its scene file's camera (`camera`)."""

    centre: tuple[float, float, float]
    size: tuple[float, float, float]
    tilt: float
    surface: tuple[float, float, float]
    water_top: tuple[float, float, float]
    water_bottom: tuple[float, float, float]


SHOTS = {
    # a rock shelf 11 cm long, 2 cm thick, rising 22 degrees to the right, over a seabed leak
    "leak-overhang": Shot(
        centre=(0.0, 0.0, -0.004),
        size=(0.11, 0.02, 0.05),
        tilt=22.0,
        surface=(0.36, 0.33, 0.26),
        water_top=(0.10, 0.27, 0.26),
        water_bottom=(0.03, 0.10, 0.10),
    ),
    # a mask's lower edge seen from beside the diver: a dark slab 9 cm wide, tilted 8 degrees
    "diver-mask": Shot(
        centre=(-0.03, 0.03, -0.01),
        size=(0.09, 0.028, 0.06),
        tilt=8.0,
        surface=(0.05, 0.06, 0.07),
        water_top=(0.06, 0.28, 0.45),
        water_bottom=(0.02, 0.09, 0.18),
    ),
}


def slab_frame(shot: Shot) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The slab's centre, its rotation (columns: along the slope, its normal, depth) and half
    sizes along them."""
    turn = math.radians(shot.tilt)
    rotation = np.array(
        [[math.cos(turn), -math.sin(turn), 0.0], [math.sin(turn), math.cos(turn), 0.0], [0, 0, 1]]
    )
    return np.array(shot.centre), rotation, np.array(shot.size) / 2


def write_obj(path: Path, shot: Shot) -> None:
    """The slab as a closed OBJ mesh, metres."""
    centre, rotation, half = slab_frame(shot)
    local = np.array([(x, y, z) for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)]) * half
    corners = local @ rotation.T + centre
    lines = [f"v {x:.9g} {y:.9g} {z:.9g}" for x, y, z in corners]
    lines += [f"f {a + 1} {b + 1} {c + 1}" for a, b, c in BOX_FACES]
    path.write_text("\n".join(lines) + "\n")


def camera(name: str) -> tuple[np.ndarray, np.ndarray, float]:
    """The position, target and horizontal field of view (degrees) of the camera of
    ``scenes/NAME.yaml``, as the file gives them (read as YAML: the scene itself names the
    files made here)."""
    from ruamel.yaml import YAML

    given = YAML(typ="safe").load((ROOT / "scenes" / f"{name}.yaml").read_text())
    lens = given["render"]["camera"]
    return np.array(lens["position"], float), np.array(lens["target"], float), float(lens["fov"])


def _rays(name: str) -> tuple[np.ndarray, np.ndarray]:
    """The scene's camera position and (HEIGHT, WIDTH, 3) unit directions through the pixel
    centres (a pinhole, +y up)."""
    position, target, fov = camera(name)
    forward = target - position
    forward /= np.linalg.norm(forward)
    right = np.cross(forward, [0.0, 1.0, 0.0])
    right /= np.linalg.norm(right)
    up = np.cross(right, forward)
    tangent = math.tan(math.radians(fov) / 2)
    across = ((np.arange(WIDTH) + 0.5) / WIDTH * 2 - 1) * tangent
    down = (1 - (np.arange(HEIGHT) + 0.5) / HEIGHT * 2) * tangent * HEIGHT / WIDTH
    directions = (
        forward + across[None, :, None] * right + down[:, None, None] * up
    )  # (HEIGHT, WIDTH, 3)
    return position, directions / np.linalg.norm(directions, axis=-1, keepdims=True)


def _texture(points: np.ndarray) -> np.ndarray:
    """A rock's mottling at (..., 3) points, about -1 to 1: sinusoids of wavelengths from 1 mm
    to 4 cm, the longer ones stronger, as a rough surface's are."""
    rng = np.random.default_rng(31)
    count = 48
    frequencies = np.geomspace(150.0, 6000.0, count)
    waves = rng.normal(size=(count, 3))
    waves *= (frequencies / np.linalg.norm(waves, axis=1))[:, None]
    phases = rng.uniform(0, 2 * math.pi, count)
    weights = (150.0 / frequencies) ** 0.5
    return np.sin(points @ waves.T + phases) @ weights / weights.sum() * 2.0


def plate(name: str) -> np.ndarray:
    """(HEIGHT, WIDTH, 3) sRGB-encoded values in 0-1: the slab and the water behind it, as the
    scene's camera films them."""
    shot = SHOTS[name]
    position, directions = _rays(name)
    centre, rotation, half = slab_frame(shot)
    # the slab's slabs: the ray in the box's own frame
    origin = (position - centre) @ rotation
    local = directions @ rotation
    with np.errstate(divide="ignore", invalid="ignore"):
        near = (-half - origin) / local
        far = (half - origin) / local
    entry = np.nanmax(np.minimum(near, far), axis=-1)
    leave = np.nanmin(np.maximum(near, far), axis=-1)
    hit = (entry <= leave) & (leave > 0)
    # which face: the axis whose entry is the last, its sign against the ray
    axis = np.argmax(np.minimum(near, far), axis=-1)
    sign = -np.sign(np.take_along_axis(local, axis[..., None], axis=-1)[..., 0])
    normal = np.zeros_like(local)
    np.put_along_axis(normal, axis[..., None], sign[..., None], axis=-1)
    normal = normal @ rotation.T
    points = position + entry[..., None] * directions
    # lit from above through the water: the top bright, the sides dim, the underside dark
    light = 0.18 + 0.82 * np.clip(normal[..., 1], 0.0, 1.0) + 0.25 * np.clip(normal[..., 2], 0, 1)
    mottling = _texture(points)
    shade = light * np.clip(1.0 + 0.45 * mottling, 0.2, 2.0)
    # growth on the lit top: greener where the mottling is high
    growth = np.clip(normal[..., 1], 0.0, 1.0) * np.clip(mottling, 0.0, 1.0)
    tint = (1 - growth[..., None]) * np.array(shot.surface) + growth[..., None] * np.array(
        [0.20, 0.34, 0.16]
    )
    surface = shade[..., None] * tint
    # the water: brighter towards the surface, with the slow swirls of silt in the light
    height = np.clip(0.5 + 0.5 * directions[..., 1] / 0.4, 0.0, 1.0)[..., None]
    silt = 1.0 + 0.06 * _texture(directions * 0.004)[..., None]
    water = silt * ((1 - height) * np.array(shot.water_bottom) + height * np.array(shot.water_top))
    # the water veils the slab with its distance, as it veils everything (a few decimetres)
    veil = 1.0 - np.exp(-np.maximum(entry, 0.0) / 0.9)[..., None]
    linear = np.where(hit[..., None], (1 - veil) * surface + veil * water, water)
    encoded = np.where(linear <= 0.0031308, 12.92 * linear, 1.055 * linear ** (1 / 2.4) - 0.055)
    return np.clip(encoded, 0.0, 1.0)


def main() -> None:
    obstacles = ROOT / "scenes" / "obstacles"
    obstacles.mkdir(parents=True, exist_ok=True)
    for name, shot in SHOTS.items():
        write_obj(obstacles / f"{name}.obj", shot)
        output = oiio.ImageOutput.create("jpg")
        path = ROOT / "scenes" / "plates" / f"{name}.jpg"
        spec = oiio.ImageSpec(WIDTH, HEIGHT, 3, "uint8")
        spec.attribute("Compression", "jpeg:90")
        assert output.open(str(path), spec), oiio.geterror()
        output.write_image(np.round(plate(name) * 255).astype(np.uint8))
        output.close()
        print(f"{path.relative_to(ROOT)}, {(obstacles / name).relative_to(ROOT)}.obj")


if __name__ == "__main__":
    main()
