"""What an output folder's manifest says of its frames, and whether the disk agrees; and a
scene whose frames must be alike however a run is cut up."""

from __future__ import annotations

import json
from pathlib import Path

from bubble_render.manifest import MANIFEST, file_record

#: realistic mode's open shutter: each frame's sub-frame states change the bubbles' shapes
#: towards the frames either side
BLURRED_SCENE = """\
version: 1
seed: 4
frames: {count: 10, fps: 1000}
bubbles:
  placed:
    - {center: [-0.0011, -0.002], radius: 0.0011}
    - {center: [0.0011, -0.002], radius: 0.001}
simulation: {mode: realistic, water: contaminated, contact_time: 0}
render:
  resolution: [48, 27]
  spp: 8
  camera: {fov: 40, position: [0, 0, 0.03], target: [0, 0, 0]}
output: {directory: OUT, formats: [exr, png]}
"""


def checksums(folder: Path) -> dict:
    """Every frame's files with their size and SHA-256, as the manifest lists them, by frame."""
    entries = json.loads((Path(folder) / MANIFEST).read_text())["frames"]
    return {frame: entry["files"] for frame, entry in entries.items()}


def temporaries(folder: Path) -> list[Path]:
    """The temporaries under `folder` (bubble-render's ``.partial`` names)."""
    return [path for path in Path(folder).rglob("*") if ".partial" in path.name]


def whole(folder: Path) -> bool:
    """Every file the manifest lists is on disk with its size and SHA-256, and no temporary is
    left."""
    on_disk = {
        frame: {name: file_record(Path(folder) / name) for name in files}
        for frame, files in checksums(folder).items()
    }
    return on_disk == checksums(folder) and not temporaries(folder)
