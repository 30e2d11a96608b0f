"""Crowds: a frame of ten thousand bubbles renders, every one of them meshed and in the EXR."""

from __future__ import annotations

import json

import numpy as np
import pytest
import trimesh

from bubble_render.cli import run
from bubble_render.render.images import read_exr

CROWD = """\
version: 1
seed: 21
frames: {count: 1}
bubbles:
  random: {count: 10000, radius: [0.05, 0.14], region: [[-25, -25], [25, 25]]}
simulation: {contour_points: 24, bottom: -30, surface: 40}
mesh: {level_of_detail: true}
render:
  resolution: [96, 54]
  spp: 2
  max_depth: 8
  camera: {fov: 40, position: [0, 0, 14], target: [0, 0, 0]}
output: {directory: OUT}
"""


@pytest.mark.slow
def test_a_frame_of_ten_thousand_bubbles_renders_each_of_them(write_scene, tmp_path):
    assert run([str(write_scene(CROWD))]) == 0
    out = tmp_path / "out"
    ply = trimesh.load(out / "meshes" / "frame.0001.ply", process=False)
    ids = np.asarray(ply.metadata["_ply_raw"]["face"]["data"]["bubble_id"])
    assert len(np.unique(ids)) == 10000  # every bubble meshed, none dropped
    spec, channels = read_exr(out / "bubbles.0001.exr")
    manifest = json.loads(
        next(
            spec.getattribute(attribute.name)
            for attribute in spec.extra_attribs
            if attribute.name.endswith("/manifest")
        )
    )
    assert len(manifest) == 10000
    covered = channels["A"] > 0.5
    assert 0.05 < covered.mean() < 0.9  # a crowd, not an empty frame nor a wall
    assert len(np.unique(channels["particleid"][covered])) > 100
