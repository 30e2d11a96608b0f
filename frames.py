"""Frame ranges and padded file-name templates, as render farms and compositors spell them."""

from __future__ import annotations

import re

__all__ = ["expand_template", "has_frame_number", "parse_frame_range"]

#: ``N``, ``A-B`` or ``A-BxS``, and ``A-B:S`` as Open Job Description writes a stepped range
_RANGE = re.compile(r"^(\d{1,12})(?:-(\d{1,12})(?:[x:](\d{1,12}))?)?$")
_PRINTF = re.compile(r"%0(\d)d")


def parse_frame_range(text: str, last: int) -> list[int]:
    """Expand a frame-range string into sorted, unique frame numbers from 1 to `last`.

    Each item is checked against ``1..last`` before it is expanded, so a range of a billion
    frames is refused without being built.

    Parameters
    ----------
    text : str
        Comma-separated items, each ``N``, ``A-B`` or ``A-BxS`` (every S-th frame from A to B;
        ``A-B:S`` too, as Open Job Description writes it).
    last : int
        The sequence's last frame (``frames.count``).

    Returns
    -------
    frames : list of int

    Raises
    ------
    ValueError
        For an item that is not a range, runs downwards, or reaches outside ``1..last``; the
        message quotes the item, shortened.

    Examples
    --------
    >>> parse_frame_range("1-5", 48)
    [1, 2, 3, 4, 5]
    >>> parse_frame_range("1-9x4", 48)
    [1, 5, 9]
    >>> parse_frame_range("1-9:4", 48)
    [1, 5, 9]
    >>> parse_frame_range("5,7,9,2-3", 48)
    [2, 3, 5, 7, 9]
    """
    frames: set[int] = set()
    for item in text.replace(" ", "").split(","):
        match = _RANGE.match(item)
        if not match:
            raise ValueError(
                f"{_quoted(item)} is not a frame range (use N, A-B or A-BxS, comma-separated)"
            )
        first = int(match[1])
        end = int(match[2]) if match[2] else first
        step = int(match[3]) if match[3] else 1
        if end < first or step < 1:
            raise ValueError(
                f"{_quoted(item)} is empty: the range must run upwards with a step of 1 or more"
            )
        if first < 1 or end > last:
            raise ValueError(f"{_quoted(item)} is outside 1-{last} (frames.count)")
        frames.update(range(first, end + 1, step))
    return sorted(frames)


def _quoted(item: str, limit: int = 40) -> str:
    """`item` quoted for a message, its middle cut out when it is long."""
    if len(item) > limit:
        item = f"{item[: limit // 2]}...{item[-limit // 2 :]}"
    return repr(item)


def has_frame_number(template: str) -> bool:
    """Whether `template` names a sequence: it holds ``#`` or printf ``%0Nd`` padding.

    Examples
    --------
    >>> has_frame_number("plates/shot.####.exr"), has_frame_number("plate_%04d.png")
    (True, True)
    >>> has_frame_number("plates/still.exr")
    False
    """
    return "#" in template or bool(_PRINTF.search(template))


def expand_template(template: str, frame: int) -> str:
    """Put a frame number into a name template with ``####`` or printf ``%04d`` padding.

    Examples
    --------
    >>> expand_template("bubbles.####", 7)
    'bubbles.0007'
    >>> expand_template("shot_%03d", 12)
    'shot_012'
    >>> expand_template("still", 3)
    'still.0003'
    """
    if "#" in template:
        return re.sub(r"#+", lambda m: f"{frame:0{len(m[0])}d}", template)
    if _PRINTF.search(template):
        return _PRINTF.sub(lambda m: f"{frame:0{int(m[1])}d}", template)
    return f"{template}.{frame:04d}"
