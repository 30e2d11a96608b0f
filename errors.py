"""The one error hierarchy of bubble-render; ``cli`` maps it to exit codes."""

from __future__ import annotations


def shortened(text: str, limit: int = 120) -> str:
    """`text` on one line, its middle cut out past `limit` characters (a hostile path or value
    quoted in a message stays readable)."""
    text = " ".join(str(text).split())
    if len(text) <= limit:
        return text
    half = (limit - 3) // 2
    return f"{text[:half]}...{text[-half:]}"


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
