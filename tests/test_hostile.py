"""The corpus of hostile input, ``tests/hostile/*.yaml``: each case is refused cleanly.

A case is a YAML file::

    why: what is hostile here (one line)
    args: [scene.yaml, --frames, 1-1000000000]   # the command line; default [scene.yaml]
    scene: |                                     # written to scene.yaml when given
      version: 1
      ...
    files:                                       # more inputs, written first (see `_make`)
      plate.exr: {image: [8, 8], value: .nan}
    exit: 2                                      # the exit code it must give
    message: frames.count                        # what its one line on stderr must say

It runs from an empty folder ``work/`` inside a folder of its own, where nothing may change: no
file written (inside ``work/`` or beside it), no temporary left, exactly one line on stderr,
naming the problem, and no traceback. Add a case for every bug found.
"""

from __future__ import annotations

import os
import struct
import zlib
from pathlib import Path

import numpy as np
import OpenImageIO as oiio
import pytest
from ruamel.yaml import YAML

from bubble_render.cli import run

CORPUS = Path(__file__).parent / "hostile"
CASES = sorted(CORPUS.glob("*.yaml"))


def _png_header(path: Path, width: int, height: int) -> None:
    """A PNG whose header claims `width` x `height` 8-bit RGB and which holds no pixels."""

    def chunk(kind: bytes, data: bytes) -> bytes:
        crc = zlib.crc32(kind + data) & 0xFFFFFFFF
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", crc)

    header = struct.pack(">IIBBBBB", width, height, 8, 2, 0, 0, 0)
    path.write_bytes(b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", header) + chunk(b"IEND", b""))


def _make(path: Path, spec) -> None:
    """Write one input file of a case: text, or a dict saying what to make.

    ``{image: [w, h], value: v}`` an image of that size filled with v (format by extension),
    ``truncate: n`` cut to its first n bytes; ``{png_header: [w, h]}`` see `_png_header`;
    ``{repeat: text, times: n}`` text n times over; ``{symlink: target}`` a symbolic link;
    ``{array: shape, value: v}`` a NumPy ``.npy`` array of that shape filled with v, and
    ``{objects: n}`` one of n Python objects (pickled).
    """
    path.parent.mkdir(parents=True, exist_ok=True)
    if isinstance(spec, str):
        path.write_text(spec, encoding="utf-8")
    elif "image" in spec:
        width, height = spec["image"]
        pixels = np.full((height, width, 3), float(spec.get("value", 0.5)), np.float32)
        assert oiio.ImageBuf(pixels).write(str(path))
        if "truncate" in spec:
            path.write_bytes(path.read_bytes()[: spec["truncate"]])
    elif "png_header" in spec:
        _png_header(path, *spec["png_header"])
    elif "repeat" in spec:
        path.write_text(spec["repeat"] * spec["times"], encoding="utf-8")
    elif "symlink" in spec:
        path.symlink_to(spec["symlink"])
    elif "array" in spec:
        np.save(path, np.full(spec["array"], float(spec.get("value", 0.0))))
    elif "objects" in spec:
        np.save(path, np.array([{}] * spec["objects"], dtype=object), allow_pickle=True)
    else:
        raise ValueError(f"unknown input kind {spec!r}")


def _tree(root: Path) -> dict[str, tuple]:
    """Every entry under `root`: kind, size and modification time (links not followed)."""
    entries = {}
    for folder, names, files in os.walk(root):
        for name in names + files:
            path = Path(folder, name)
            info = path.lstat()
            entries[str(path.relative_to(root))] = (info.st_mode, info.st_size, info.st_mtime_ns)
    return entries


def test_the_corpus_is_not_empty():
    assert len(CASES) >= 1


@pytest.mark.parametrize("case_file", CASES, ids=[case.stem for case in CASES])
def test_a_hostile_case_is_refused_cleanly(case_file, tmp_path, monkeypatch, capsys):
    case = YAML(typ="safe").load(case_file.read_text(encoding="utf-8"))
    work = tmp_path / "work"
    work.mkdir()
    (tmp_path / "victim.txt").write_text("must survive\n")
    if "scene" in case:
        (work / "scene.yaml").write_text(case["scene"], encoding="utf-8")
    for name, spec in (case.get("files") or {}).items():
        _make(work / name, spec)
    monkeypatch.chdir(work)
    before = _tree(tmp_path)
    try:
        code = run([str(arg) for arg in case.get("args", ["scene.yaml"])])
    except SystemExit as exit_:  # argparse refuses a flag by exiting
        code = exit_.code
    captured = capsys.readouterr()
    lines = [line for line in captured.err.splitlines() if line.strip()]
    assert code == case["exit"], (captured.err, captured.out)
    assert len(lines) == 1, captured.err
    assert "Traceback" not in captured.err
    assert case["message"] in lines[0], lines[0]
    assert captured.out == ""
    assert _tree(tmp_path) == before  # nothing written, nothing left behind
