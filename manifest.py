"""The output folder's manifest, ``manifest.json``: which frames are whole, and of which look.

Format::

    {"format": "bubble-render-manifest", "version": 1,
     "frames": {"12": {"render_hash": "3f0c...", "seconds": 1.84,
                       "files": {"bubbles.0012.exr": {"bytes": 1012345, "sha256": "9ac1..."},
                                 ...}}}}

File names are relative to the output folder. A frame is done (`done`) when its entry has the
render hash asked for and every file it lists is there with that size and SHA-256. A frame's
files are written under temporary names, then renamed into place with its entry written, in
one step under an exclusive lock on ``manifest.json.lock`` (`commit`): the entry is the commit
point. A run killed between the renames leaves files without an entry (or with an older one
that no longer matches them), so the frame renders again. Processes rendering into one folder
(farm chunks, Dask workers) each add their entries under the lock; two that render the same
frame commit one after the other, and the last one's files and entry stand together.
"""

from __future__ import annotations

import fcntl
import hashlib
import json
import os
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from bubble_render.errors import OutputError
from bubble_render.files import read_bounded, write_bytes

__all__ = ["MANIFEST", "commit", "done", "file_record", "read_manifest"]

MANIFEST = "manifest.json"
FORMAT, VERSION = "bubble-render-manifest", 1
#: the largest manifest read: a frame's entry takes some 150 bytes a file, so this holds some
#: 100 000 frames of five files; a larger one is not this program's, and its frames render again
MAX_MANIFEST_BYTES = 64 << 20
#: bytes read at a time while hashing
_CHUNK = 1 << 20


def file_record(path: Path) -> dict[str, object]:
    """The size and SHA-256 of the file at `path`."""
    digest = hashlib.sha256()
    with open(path, "rb") as stream:
        while block := stream.read(_CHUNK):
            digest.update(block)
    return {"bytes": path.stat().st_size, "sha256": digest.hexdigest()}


def read_manifest(directory: Path) -> dict[int, dict]:
    """The frames' entries of `directory`'s manifest, by frame, each one of the format's shape;
    none when there is no manifest or it is not one: not a regular file of at most
    `MAX_MANIFEST_BYTES` (a link, a FIFO, a device), not JSON (or nested past what the parser
    takes), not of the format. A frame whose entry is not of the format's shape is left out.
    Their frames then render again, and the next commit writes a new manifest (over a link, the
    link itself: what it points at stays as it is)."""
    text = read_bounded(Path(directory) / MANIFEST, MAX_MANIFEST_BYTES)
    if text is None:
        return {}
    try:
        document = json.loads(text)
    except (ValueError, RecursionError):
        return {}
    if not isinstance(document, dict):
        return {}
    frames = document.get("frames")
    if document.get("format") != FORMAT or document.get("version") != VERSION:
        return {}
    if not isinstance(frames, dict):
        return {}
    entries = {}
    for key, entry in frames.items():
        frame = _frame_number(key)
        if frame is not None and _is_entry(entry):
            entries[frame] = entry
    return entries


def _frame_number(key: object) -> int | None:
    """A manifest's frame key as its frame number (decimal digits, at most nine), or None."""
    if isinstance(key, str) and key.isdigit() and len(key) <= 9 and key.isascii():
        return int(key)
    return None


def _is_entry(entry: object) -> bool:
    """Whether `entry` has the shape of a frame's record: its render hash, its seconds and each
    file's size and SHA-256."""
    if not isinstance(entry, dict) or not isinstance(entry.get("render_hash"), str):
        return False
    seconds = entry.get("seconds")
    if isinstance(seconds, bool) or not isinstance(seconds, int | float):
        return False
    files = entry.get("files")
    if not isinstance(files, dict):
        return False
    return all(
        isinstance(name, str)
        and isinstance(record, dict)
        and isinstance(record.get("bytes"), int)
        and not isinstance(record.get("bytes"), bool)
        and isinstance(record.get("sha256"), str)
        for name, record in files.items()
    )


def done(directory: Path, entry: dict | None, render_hash: str, paths: list[Path]) -> bool:
    """Whether a frame's manifest `entry` is of `render_hash` and lists exactly the files at
    `paths`, each there with its recorded size and SHA-256."""
    if entry is None or entry.get("render_hash") != render_hash:
        return False
    files = entry.get("files", {})
    names = {_relative(directory, path): path for path in paths}
    if set(files) != set(names):
        return False
    for name, path in names.items():
        try:
            if path.stat().st_size != files[name]["bytes"] or file_record(path) != files[name]:
                return False
        except (OSError, KeyError, TypeError):
            return False
    return True


def commit(
    directory: Path, frame: int, render_hash: str, seconds: float, staged: dict[Path, Path]
) -> None:
    """Rename each staged temporary (final path to temporary) into place and record the frame,
    together under the manifest's lock.

    Raises
    ------
    OutputError
        When the folder cannot be written.
    """
    directory = Path(directory)
    files = {
        _relative(directory, final): file_record(temporary) for final, temporary in staged.items()
    }
    entry = {"render_hash": render_hash, "seconds": round(float(seconds), 3), "files": files}
    with _locked(directory):
        try:
            for final, temporary in staged.items():
                os.replace(temporary, final)
        except OSError as error:
            raise OutputError(f"cannot write {str(final)!r}: {error.strerror or error}") from None
        frames = read_manifest(directory)
        frames[frame] = entry
        document = {
            "format": FORMAT,
            "version": VERSION,
            "frames": {str(number): frames[number] for number in sorted(frames)},
        }
        write_bytes(directory / MANIFEST, json.dumps(document, indent=1).encode("utf-8"))


@contextmanager
def _locked(directory: Path) -> Iterator[None]:
    """An exclusive lock on the folder's manifest, held by this process while in the block."""
    try:
        handle = os.open(directory / f"{MANIFEST}.lock", os.O_RDWR | os.O_CREAT | os.O_NOFOLLOW)
    except OSError as error:
        raise OutputError(f"cannot lock {str(directory / MANIFEST)!r}: {error.strerror}") from None
    try:
        fcntl.flock(handle, fcntl.LOCK_EX)
        yield
    finally:
        os.close(handle)  # and with it the lock


def _relative(directory: Path, path: Path) -> str:
    return Path(os.path.relpath(path, directory)).as_posix()
