"""The one error hierarchy of bubble-render and the wording its messages share; ``cli`` maps it
to exit codes."""

from __future__ import annotations

import stat


def shortened(text: str, limit: int = 120) -> str:
    """`text` on one line, its middle cut out past `limit` characters (a hostile path or value
    quoted in a message stays readable)."""
    text = " ".join(str(text).split())
    if len(text) <= limit:
        return text
    half = (limit - 3) // 2
    return f"{text[:half]}...{text[-half:]}"


def one_line(text: str) -> str:
    """`text` with its lines and runs of spaces joined by single spaces."""
    return " ".join(text.split())


def quoted(text: str, limit: int = 40) -> str:
    """`text` quoted for a message (escapes shown), its middle cut out when it is long."""
    if len(text) > limit:
        return f"{text[: limit // 2]!r}...{text[-limit // 2 :]!r} ({len(text)} characters)"
    return repr(text)


def os_reason(error: Exception) -> str:
    """An OS error's reason alone (the file is named already)."""
    return error.strerror if isinstance(error, OSError) and error.strerror else str(error)


def file_kind(mode: int) -> str:
    """What a file of `mode` is when it is not a regular file ('a directory'), or ''."""
    kinds = {
        stat.S_ISDIR: "a directory",
        stat.S_ISFIFO: "a FIFO",
        stat.S_ISCHR: "a character device",
        stat.S_ISBLK: "a block device",
        stat.S_ISSOCK: "a socket",
    }
    return next((kind for test, kind in kinds.items() if test(mode)), "")


class BubbleRenderError(Exception):
    """Root of every error bubble-render raises on purpose."""


class SceneError(BubbleRenderError):
    """A scene file, or a command-line override of it, that cannot be used (exit code 2)."""

    def __init__(self, message: str, source: str = "", line: int = 0, col: int = 0, key: str = ""):
        self.message = message
        self.source = source
        self.line = line
        self.col = col
        self.key = key
        super().__init__(str(self))

    def __str__(self) -> str:
        where = shortened(self.source)
        if self.line:
            where = f"{where}:{self.line}:{self.col}"
        key = f" {self.key}:" if self.key else ""
        return f"{where}:{key} {self.message}" if where else f"{key.strip()} {self.message}".strip()


class SimulationError(BubbleRenderError):
    """A numerical failure during the simulation (names the frame and the bubble)."""


class MeshError(BubbleRenderError):
    """A bubble's mesh that fails its checks (names the bubble and what is wrong)."""


class OutputError(BubbleRenderError):
    """An output file or folder that cannot be written (exit code 1)."""


class RenderError(BubbleRenderError):
    """Mitsuba could not be set up or could not render."""
