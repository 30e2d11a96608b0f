"""Shared fixtures: Mitsuba variants this machine can run, a seeded generator, tiny scenes."""

from __future__ import annotations

import io
import textwrap
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from ruamel.yaml import YAML

from bubble_render.render import variant as variants

VARIANTS = ("scalar_rgb", "llvm_ad_rgb")


def _skip_reason(name: str) -> str:
    import mitsuba as mi

    if name not in mi.variants():
        return f"{name} is not in this Mitsuba build"
    if name.startswith("llvm") and not variants.llvm_usable():
        return f"{name} needs libLLVM {variants.MIN_LLVM}+ (apt-get install libllvm19)"
    return ""


@pytest.fixture(params=VARIANTS)
def variant(request) -> str:
    """Each Mitsuba variant the machine can run; the others are skipped with the reason."""
    reason = _skip_reason(request.param)
    if reason:
        pytest.skip(reason)
    return request.param


@pytest.fixture(scope="module", params=VARIANTS)
def module_variant(request) -> str:
    """`variant`, for a module's fixtures that render once for all of its tests."""
    reason = _skip_reason(request.param)
    if reason:
        pytest.skip(reason)
    return request.param


@pytest.fixture
def jit_variant() -> str:
    """The JIT variant this machine runs (llvm_ad_rgb), or a skip with the reason."""
    reason = _skip_reason("llvm_ad_rgb")
    if reason:
        pytest.skip(reason)
    return "llvm_ad_rgb"


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(20201234)


TINY_SCENE = """\
version: 1
seed: 5
frames: {count: 3, fps: 24}
bubbles:
  placed:
    - {center: [-0.8, 0.0], radius: 0.6}
    - {center: [0.9, 0.1], radius: 0.5}
render:
  resolution: [64, 40]
  spp: 4
  max_depth: 12
  camera: {fov: 40, position: [0, 0, 8], target: [0, 0, 0]}
output:
  directory: OUT
"""


def changed(text: str, changes: dict[str, Any]) -> str:
    """Scene YAML `text` with dotted keys set (``{"render.spp": 2}``; None removes a key),
    as YAML again. A key whose parent is not a mapping raises, rather than doing nothing."""
    data = YAML(typ="safe").load(text)
    for dotted, value in changes.items():
        *parents, leaf = dotted.split(".")
        node = data
        for part in parents:
            node = node.setdefault(part, {})
        if value is None:
            del node[leaf]  # a key that is not there raises
        else:
            node[leaf] = value
    stream = io.StringIO()
    YAML(typ="safe").dump(data, stream)
    return stream.getvalue()


@pytest.fixture
def write_scene(tmp_path: Path):
    """Write a scene file (the tiny default, or given text, with `changes` as in `changed`)
    into tmp_path and return its path.

    ``OUT`` in the text becomes a fresh output folder under tmp_path.
    """

    def write(
        text: str = TINY_SCENE, name: str = "scene.yaml", changes: dict[str, Any] | None = None
    ) -> Path:
        return scene_file(tmp_path, text, name, changes)

    return write


def scene_file(
    folder: Path,
    text: str = TINY_SCENE,
    name: str = "scene.yaml",
    changes: dict[str, Any] | None = None,
) -> Path:
    """`write_scene`'s file, in `folder` (``OUT`` in the text its ``out``)."""
    text = textwrap.dedent(text).replace("OUT", str(folder / "out"))
    path = folder / name
    path.write_text(changed(text, changes) if changes else text)
    return path
