"""What identifies a run's results: the hashes that decide whether a file is still good, and
the render's sample seed.

`simulation_hash` keys the simulation files (`sim/records.py`), `render_hash` a frame's entry
in the output folder's manifest (`manifest.py`), `scene_hash` the EXR header's ``sceneHash``;
`render_seed` is Mitsuba's sample seed of a frame.
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

from bubble_render import __version__
from bubble_render.scene import Scene

__all__ = ["render_hash", "render_seed", "scene_hash", "simulation_hash"]


def simulation_hash(scene: Scene) -> str:
    """SHA-256 of what decides the motion: the settings (seed, frames, bubbles, simulation, and
    the world the bubbles move in) as validated, overrides included, and bubble-render's
    version, with the bytes of each obstacle's file and of a velocity grid's. The simulation
    files stay good for a scene whose look changes, and not for another version's simulator or
    a changed obstacle or grid."""
    include = {"seed", "frames", "bubbles", "simulation", "world"}
    settings = scene.model_dump(mode="json", include=include)
    from bubble_render.sim.flow import MAX_GRID_BYTES
    from bubble_render.sim.obstacles import MAX_OBSTACLE_BYTES

    obstacles = [
        _file_digest(scene.resolve_input(obstacle.file), MAX_OBSTACLE_BYTES)
        for obstacle in scene.world.obstacles
    ]
    files = {"settings": settings, "version": __version__, "obstacles": obstacles}
    grid = scene.world.flow.grid
    if grid is not None:  # (without one, the key of every earlier scene stays as it was)
        files["flow grid"] = _file_digest(scene.resolve_input(grid.file), MAX_GRID_BYTES)
    return _digest(files)


def _file_digest(path: Path, limit: int) -> str:
    """SHA-256 of a regular input file's bytes (an obstacle, a velocity grid), read in blocks;
    its name where it is no regular file, is larger than `limit` bytes, or cannot be read
    (preflight refuses each): a FIFO is not waited on, a huge file not read."""
    import stat

    try:
        status = path.stat()
        if not stat.S_ISREG(status.st_mode) or status.st_size > limit:
            return str(path)
        with path.open("rb") as handle:
            return hashlib.file_digest(handle, "sha256").hexdigest()
    except OSError:
        return str(path)


def scene_hash(scene: Scene) -> str:
    """SHA-256 of the scene as validated (overrides included; where its files go,
    ``output.directory``, left out) and bubble-render's version."""
    settings = scene.model_dump(mode="json", exclude={"output": {"directory"}})
    return _digest({"settings": settings, "version": __version__})


def render_hash(scene: Scene, variant: str) -> str:
    """SHA-256 of what decides a frame's files: the scene (`scene_hash`) and the Mitsuba
    variant that renders it. A frame recorded with another is rendered again on resume."""
    return _digest({"scene": scene_hash(scene), "variant": variant})


def render_seed(scene: Scene, frame: int) -> int:
    """Mitsuba's sample seed: a function of the scene seed and the frame only, below 2^31 (the
    EXR header keeps it as a signed 32-bit integer)."""
    return (scene.seed * 1_000_003 + frame) % (1 << 31)


def _digest(settings: dict) -> str:
    return hashlib.sha256(json.dumps(settings, sort_keys=True).encode("utf-8")).hexdigest()
