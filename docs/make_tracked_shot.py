"""Make the synthetic tracked shot of ``scenes/tracked-reef.yaml``: a plate sequence filmed by a
known moving camera, and that camera's track as Nuke's ``.chan`` and as a USD stage.

Run by hand from the repository root: ``.venv/bin/python docs/make_tracked_shot.py`` (options:
``--frames``, ``--folder``, ``--size``). Pure numpy with fixed numbers, so it makes the same
files everywhere: a handheld camera dollies 6 cm to the right over a second while it pans to
keep the bubbles' column in view, bobbing and rolling a little, in front of a reef wall 0.6 m
behind the column (a rock face of overlapping blobs, sand below, blue-green water veiling it).
Each plate is the wall as that camera's pinhole sees it, so the track fits the plates exactly:
a matchmove that is right by construction. The plates and tracks are dedicated to the public
domain (CC0 1.0), as the other generated plates are.
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import numpy as np
import OpenImageIO as oiio

from bubble_render.render.track import euler_rotation

ROOT = Path(__file__).resolve().parents[1]
#: the shot's first frame number, as a plate sequence from a film scan is numbered
SHOT_START = 1001
HORIZONTAL_FOV = 40.0
#: the wall's plane, metres: z = WALL_Z, the bubbles' column standing at z = 0
WALL_Z = -0.6
#: what the camera looks at: the column's middle
LOOK_AT = np.array([0.0, 0.0, 0.0])


def rotation(x: float, y: float, z: float) -> np.ndarray:
    """Camera to world of Euler angles in degrees, Nuke's order ZXY (Ry Rx Rz)."""
    return euler_rotation(np.array([x, y, z]), "ZXY")[0]


def camera_path(frames: int) -> list[tuple[np.ndarray, tuple[float, float, float]]]:
    """(centre, Euler angles) a frame: a dolly from x = -3 cm to +3 cm at 0.15 m from the
    column, panning to keep it near the centre, with a handheld bob and roll."""
    poses = []
    for index in range(frames):
        along = index / max(frames - 1, 1)
        centre = np.array(
            [
                -0.03 + 0.06 * along,
                0.004 * math.sin(2 * math.pi * 1.3 * along),
                0.15 + 0.01 * math.sin(math.pi * along),
            ]
        )
        sway = np.array([0.004 * math.sin(2 * math.pi * 0.7 * along), 0.0, 0.0])
        to_column = LOOK_AT + sway - centre
        yaw = math.degrees(math.atan2(-to_column[0], -to_column[2]))
        pitch = math.degrees(math.atan2(to_column[1], math.hypot(to_column[0], to_column[2])))
        roll = 1.2 * math.sin(2 * math.pi * 0.9 * along + 0.4)
        poses.append((centre, (pitch, yaw, roll)))
    return poses


def _wall(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """The reef wall's linear colour at wall coordinates (metres): rocks, sand, a veil."""
    rng = np.random.default_rng(1001)
    height, lit = np.zeros_like(x), np.zeros_like(x)
    for _ in range(220):  # overlapping rounded rocks, lit from above
        cx, cy = rng.uniform(-0.7, 0.7), rng.uniform(-0.2, 0.45)
        size = rng.uniform(0.015, 0.07)
        bump = 1.0 - ((x - cx) ** 2 + (y - cy) ** 2) / size**2
        above = bump > height
        height = np.where(above, bump, height)
        lit = np.where(above, 0.5 + 0.5 * (y - cy) / size, lit)
    texture = sum(
        np.sin(frequency * (x * math.cos(angle) + y * math.sin(angle)) + phase)
        for frequency, angle, phase in rng.uniform([60, 0, 0], [300, math.pi, 2 * math.pi], (24, 3))
    )
    rock = np.clip(height, 0.0, 1.0)
    shade = (0.25 + 0.75 * np.clip(lit, 0, 1)) * (0.55 + 0.45 * np.sqrt(rock)) + 0.03 * texture
    colour = np.where(
        (rock > 0)[..., None],
        shade[..., None] * np.array([0.50, 0.42, 0.30]),
        (0.45 + 0.03 * texture)[..., None] * np.array([0.62, 0.58, 0.45]),
    )
    sand = np.clip((-0.1 - y) / 0.06, 0.0, 1.0)[..., None]
    colour = (1 - sand) * colour + sand * np.array([0.66, 0.62, 0.48])
    water = np.array([0.05, 0.30, 0.34]) * (0.8 + 0.4 * np.clip(y + 0.3, 0, 1))[..., None]
    return 0.7 * colour * np.array([0.45, 0.85, 0.9]) + 0.3 * water


def plate(centre: np.ndarray, axes: np.ndarray, width: int, height: int) -> np.ndarray:
    """(height, width, 3) sRGB-encoded values in 0-1: the wall as the pinhole sees it."""
    tangent = math.tan(math.radians(HORIZONTAL_FOV) / 2)
    columns = ((np.arange(width) + 0.5) / width * 2 - 1) * tangent
    rows = (1 - (np.arange(height) + 0.5) / height * 2) * tangent * height / width
    local = np.stack(np.broadcast_arrays(columns[None, :], rows[:, None], -1.0), axis=-1)
    direction = local @ axes.T
    distance = (WALL_Z - centre[2]) / direction[..., 2]
    hit = centre + distance[..., None] * direction
    linear = np.maximum(_wall(hit[..., 0], hit[..., 1]), 0.0)
    encoded = np.where(linear <= 0.0031308, 12.92 * linear, 1.055 * linear ** (1 / 2.4) - 0.055)
    return np.clip(encoded, 0.0, 1.0)


def write_chan(path: Path, poses) -> None:
    """Nuke's ``.chan``: frame, translation, rotation (ZXY, degrees), vertical field of view."""
    aspect = 16 / 9
    vertical = 2 * math.degrees(math.atan(math.tan(math.radians(HORIZONTAL_FOV / 2)) / aspect))
    lines = [
        " ".join(f"{value:.8f}" for value in (SHOT_START + index, *centre, *angles, vertical))
        for index, (centre, angles) in enumerate(poses)
    ]
    path.write_text("\n".join(lines) + "\n")


def write_usd(path: Path, poses) -> None:
    """A USD stage in metres: one camera, its transform a time sample a frame."""
    from pxr import Gf, Usd, UsdGeom

    stage = Usd.Stage.CreateNew(str(path))
    UsdGeom.SetStageMetersPerUnit(stage, 1.0)
    UsdGeom.SetStageUpAxis(stage, UsdGeom.Tokens.y)
    stage.SetStartTimeCode(SHOT_START)
    stage.SetEndTimeCode(SHOT_START + len(poses) - 1)
    camera = UsdGeom.Camera.Define(stage, "/shot/camera")
    # USD's lens is in tenths of the stage's unit: 36 mm is 0.36 on a stage in metres
    camera.CreateHorizontalApertureAttr(0.36)
    camera.CreateFocalLengthAttr(0.18 / math.tan(math.radians(HORIZONTAL_FOV / 2)))
    transform = camera.AddTransformOp()
    for index, (centre, angles) in enumerate(poses):
        matrix = np.eye(4)
        matrix[:3, :3] = rotation(*angles).T  # USD's rows are the camera's axes
        matrix[3, :3] = centre
        transform.Set(Gf.Matrix4d(matrix.tolist()), Usd.TimeCode(SHOT_START + index))
    stage.GetRootLayer().Save()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=24)
    parser.add_argument("--folder", type=Path, default=ROOT / "scenes")
    parser.add_argument("--size", type=int, nargs=2, default=(640, 360))
    options = parser.parse_args()
    poses = camera_path(options.frames)
    plates = options.folder / "plates" / "tracked-reef"
    tracks = options.folder / "tracks"
    plates.mkdir(parents=True, exist_ok=True)
    tracks.mkdir(parents=True, exist_ok=True)
    for index, (centre, angles) in enumerate(poses):
        pixels = plate(centre, rotation(*angles), *options.size)
        output = oiio.ImageOutput.create("jpg")
        path = plates / f"reef.{SHOT_START + index}.jpg"
        spec = oiio.ImageSpec(options.size[0], options.size[1], 3, "uint8")
        spec.attribute("Compression", "jpeg:88")
        assert output.open(str(path), spec), oiio.geterror()
        output.write_image(np.round(pixels * 255).astype(np.uint8))
        output.close()
    write_chan(tracks / "tracked-reef.chan", poses)
    write_usd(tracks / "tracked-reef.usda", poses)
    print(f"{len(poses)} plates in {plates}, tracks in {tracks}")


if __name__ == "__main__":
    main()
