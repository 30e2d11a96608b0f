"""Writing output files so that nothing is lost: unique temporaries, fsync, then rename.

A file is written under a fresh temporary name in its own folder (``mkstemp``: created
exclusively, so a link planted there is never followed, and two runs never share one; the name
carries the host and process id, so that a later run removes what a killed one left), flushed
to disk, then renamed over its target in one step: a reader sees the old file or the whole new
one. Any failure, an interrupt or a stop included, removes the temporary on the way out.
"""

from __future__ import annotations

import errno
import os
import re
import socket
import stat
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import BinaryIO

from bubble_render.errors import OutputError

__all__ = [
    "atomic_path",
    "atomic_stream",
    "read_bounded",
    "regular_file",
    "remove_stale",
    "staged_path",
    "write_bytes",
]

#: the process' umask, read once (reading it means setting it, which threads must not race)
_UMASK = os.umask(0)
os.umask(_UMASK)
#: this host's name as temporaries carry it (letters, digits and _ only)
_HOST = re.sub(r"[^A-Za-z0-9_]", "_", socket.gethostname()) or "host"
#: a temporary's name: ``.<target name>.<host>-<pid>.<mkstemp's 8>.partial<extension>``
_TEMPORARY = re.compile(r"^\..+\.(?P<host>[A-Za-z0-9_]+)-(?P<pid>\d+)\.[A-Za-z0-9_]{8}\.partial")


@contextmanager
def atomic_path(path: str | Path) -> Iterator[Path]:
    """A fresh, empty temporary file beside `path`, for a writer that needs a file name.

    It keeps `path`'s extension (image libraries choose the format by it). On leaving the block
    without an error it is flushed to disk and renamed over `path`; on any error it is removed.

    Raises
    ------
    OutputError
        When the folder or the file cannot be written (``cannot write PATH: reason``).
    """
    path = Path(path)
    temporary = staged_path(path)
    try:
        yield temporary
        _flush_to_disk(temporary)
        os.replace(temporary, path)
    except OSError as error:
        raise _output_error(path, error) from None
    finally:
        temporary.unlink(missing_ok=True)


def staged_path(path: str | Path) -> Path:
    """A fresh, empty temporary file beside `path`, with its extension, named for the host and
    process that own it (`remove_stale` knows it by that name); the caller renames or removes it.

    Raises
    ------
    OutputError
        When the folder cannot be written.
    """
    path = Path(path)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        handle, name = tempfile.mkstemp(
            prefix=f".{path.name}.{_HOST}-{os.getpid()}.",
            suffix=f".partial{path.suffix}",
            dir=path.parent,
        )
    except OSError as error:
        raise _output_error(path, error) from None
    # mkstemp makes it private (0600); a frame is as readable as any file this process makes
    os.fchmod(handle, 0o666 & ~_UMASK)
    os.close(handle)
    return Path(name)


def remove_stale(directory: str | Path) -> list[Path]:
    """Remove the temporaries under `directory` (its subfolders too) that a process of this
    host left when it was killed (its process id no longer runs); those of running processes
    and other hosts stay. The removed paths."""
    removed = []
    for folder, _, names in os.walk(directory):
        for name in names:
            owner = _TEMPORARY.match(name)
            if owner and owner["host"] == _HOST and not _running(int(owner["pid"])):
                path = Path(folder) / name
                path.unlink(missing_ok=True)
                removed.append(path)
    return removed


def _running(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except (ProcessLookupError, OverflowError):  # no process has it, or none could (20 digits)
        return False
    except PermissionError:  # another user's process
        return True
    return True


@contextmanager
def atomic_stream(path: str | Path) -> Iterator[BinaryIO]:
    """A binary stream onto a fresh temporary beside `path`, renamed over it when done."""
    with atomic_path(path) as temporary:
        # O_NOFOLLOW: the name is ours from mkstemp; should anyone swap in a link, refuse it
        handle = os.open(temporary, os.O_WRONLY | os.O_TRUNC | os.O_NOFOLLOW)
        with os.fdopen(handle, "wb") as stream:
            yield stream


def write_bytes(path: str | Path, data: bytes) -> None:
    """Write `data` as the whole of `path`, atomically."""
    with atomic_stream(path) as stream:
        stream.write(data)


def _flush_to_disk(path: Path) -> None:
    handle = os.open(path, os.O_RDONLY | os.O_NOFOLLOW)
    try:
        os.fsync(handle)
    finally:
        os.close(handle)


def _output_error(path: Path, error: OSError) -> OutputError:
    reason = error.strerror or str(error)
    if error.errno == errno.ENOSPC:
        reason = "no space left on the device"
    return OutputError(f"cannot write {str(path)!r}: {reason}")


def read_bounded(path: Path, limit: int) -> str | None:
    """The text of `path` when it is a regular file (not a link) of at most `limit` bytes in
    UTF-8, else None; a FIFO or a device is refused as it is opened, without waiting."""
    try:
        handle = os.open(path, os.O_RDONLY | os.O_NOFOLLOW | os.O_NONBLOCK)
    except OSError:
        return None
    try:
        status = os.fstat(handle)
        if not stat.S_ISREG(status.st_mode) or status.st_size > limit:
            return None
        chunks, size = [], 0
        while size <= limit and (chunk := os.read(handle, limit + 1 - size)):
            chunks.append(chunk)
            size += len(chunk)
        data = b"".join(chunks)
    except OSError:
        return None
    finally:
        os.close(handle)
    if len(data) > limit:
        return None
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError:
        return None


def regular_file(path: str | Path, limit: int) -> os.stat_result:
    """The status of the input file at `path` (an obstacle, a velocity grid), which must be a
    regular file of at most `limit` bytes: a FIFO is never waited on, a device never read.

    Raises
    ------
    ValueError
        Naming what is wrong: it cannot be read, is not a regular file, or is too large.
    """
    try:
        status = os.stat(path)
    except OSError as error:
        raise ValueError(f"cannot be read: {error.strerror}") from None
    if not stat.S_ISREG(status.st_mode):
        raise ValueError("is not a regular file")
    if status.st_size > limit:
        raise ValueError(f"is over {limit >> 20} MB")
    return status
