"""Reading a scene file: YAML, ``extends``, overrides, and errors that point at the file.

Errors point at the offending spot of the file: ``scene.yaml:LINE:COL: key.path: message``.
Hostile input is refused before it costs time or memory: only a regular file of at most
`MAX_SCENE_BYTES` is read; YAML nested deeper than `MAX_DEPTH`, or larger than `MAX_NODES`
once its aliases are expanded, is refused while it is parsed. Loading is pure: it reads the
scene file (and the files it extends) and nothing else; what a run needs of the machine (the
images, memory, colour spaces) `preflight.check_machine` checks.
"""

from __future__ import annotations

import os
import warnings
from pathlib import Path
from typing import Any

from pydantic import ValidationError
from ruamel.yaml import YAML
from ruamel.yaml.comments import CommentedMap, CommentedSeq
from ruamel.yaml.constructor import ConstructorError, RoundTripConstructor
from ruamel.yaml.error import MarkedYAMLError, StreamMark
from ruamel.yaml.events import AliasEvent, CollectionEndEvent, CollectionStartEvent, ScalarEvent
from ruamel.yaml.parser import RoundTripParser
from ruamel.yaml.reader import ReaderError

from bubble_render.errors import SceneError, file_kind, one_line, os_reason, quoted
from bubble_render.frames import expand_template
from bubble_render.scene import (
    BUILTIN_BACKGROUND,
    DAYLIGHT_ENVIRONMENT,
    PLATE_ENVIRONMENT,
    Scene,
    expand_home,
    path_problem,
)

__all__ = [
    "EXTENDS_DESCRIPTION",
    "MAX_DEPTH",
    "MAX_NODES",
    "MAX_SCENE_BYTES",
    "key_path",
    "load_scene",
    "parse_scene",
    "parse_value",
    "with_overrides",
]

#: the largest scene file read (the shipped scenes are 2 KB; this holds 1500 placed bubbles)
MAX_SCENE_BYTES = 64 * 1024
#: YAML collections nested deeper are refused as they are parsed (a scene nests 4 deep;
#: ruamel's composer recurses, and so does `_plain`)
MAX_DEPTH = 32
#: values (scalars and collections) a document may hold, each alias counted as the values
#: `_plain` copies out of it. ruamel's parser is pure Python, about 55 us a value on a 2-core
#: machine: the largest file is refused, if it is, within about a second, and a "billion
#: laughs" at the alias that passes the budget, before anything is copied
MAX_NODES = 20_000
#: bytes of an output file's name, frame number and extension included, leaving room for the
#: decoration of its temporary (``.NAME.XXXXXXXX.partial.exr``, `bubble_render.files`)
MAX_FILE_NAME_BYTES = 200


def load_scene(path: str | Path) -> Scene:
    """Read and validate a scene file; raise `SceneError` pointing at the first problem.

    Only a regular file of at most `MAX_SCENE_BYTES` is read: a FIFO, a device (``/dev/zero``)
    or a folder is refused before a byte of it is.
    """
    path = Path(path)
    return parse_scene(_read_scene_file(path), source=path)


def parse_scene(text: str, source: Path | None = None, seen: tuple[str, ...] = ()) -> Scene:
    """Validate YAML text as a scene; `source` names it in errors and anchors relative paths.

    A scene with ``extends: BASE.yaml`` is that scene file (itself a valid scene, read relative
    to this one's folder) with this file's keys laid over it: mappings merge key by key, any
    other value (a list included) replaces the base's. `seen` holds the files already being
    extended, so that a loop is refused."""
    name = str(source) if source is not None else "<scene>"
    try:
        document = _yaml_document(text)
    except MarkedYAMLError as error:
        line, col = _mark_position(error)
        raise SceneError(_yaml_problem(error), source=name, line=line, col=col) from None
    if not isinstance(document, dict):
        raise SceneError("a scene file is a YAML mapping (key: value)", source=name, line=1, col=1)
    if "source" in document:  # the field that says where the scene was read from
        line, col = _position(document, ("source",), key=True)
        raise SceneError("unknown key (check its spelling and level)", name, line, col, "source")
    data = _plain(document)
    if "extends" in document:
        data = _extended(document, name, source, seen or ())
    try:
        scene = Scene.model_validate({**data, "source": source})
    except ValidationError as error:
        raise _scene_error(error, document, name) from None
    _check(scene, document, name)
    scene.locate(name, _places(document))
    return scene


#: how many scene files deep ``extends`` may go
MAX_EXTENDS = 8
#: README's meaning of ``extends``, which no field holds: `parse_scene` lays the file over its
#: base before it validates it
EXTENDS_DESCRIPTION = (
    "another scene file (relative to this one's folder), itself a valid scene, that this file's "
    "keys are laid over: mappings merge key by key, any other value (a list included) replaces "
    "the base's; the base's own images are still found from its folder. A look swap is a few "
    f"lines: `scenes/swap-*.yaml` extend `default.yaml`. At most {MAX_EXTENDS} files deep; a loop "
    "is refused"
)
#: the keys that hold an input file, relative to the scene file that names them
_INPUT_KEYS = (
    ("render", "background"),
    ("render", "environment", "image"),
    ("render", "camera", "track"),
    ("output", "distortion", "stmap"),
)


def _extended(document: Any, name: str, source: Path | None, seen: tuple[str, ...]) -> dict:
    """The plain data of `document` laid over the scene file its ``extends`` names."""
    base_name = document["extends"]
    line, col = _position(document, ("extends",))
    if not isinstance(base_name, str) or not base_name.strip():
        raise SceneError("extends names a scene file (a path)", name, line, col, "extends")
    folder = source.parent if source is not None else Path.cwd()
    try:
        problem = path_problem(base_name)
        if problem:
            raise ValueError(problem)
        base_path = folder / expand_home(base_name)
    except ValueError as error:
        raise SceneError(str(error), name, line, col, "extends") from None
    real = os.path.realpath(base_path)
    if real in seen or (source is not None and real == os.path.realpath(source)):
        raise SceneError("extends itself, through the files it extends", name, line, col, "extends")
    if len(seen) >= MAX_EXTENDS:
        raise SceneError(f"extends more than {MAX_EXTENDS} files deep", name, line, col, "extends")
    trail = (*seen, *([os.path.realpath(source)] if source is not None else []))
    base = parse_scene(_read_scene_file(base_path), base_path, trail)
    base_data = base.model_dump(mode="json", exclude_unset=True, exclude={"source"})
    for keys in _INPUT_KEYS:  # the base's own relative inputs, seen from this file's folder
        parent: Any = base_data
        for key in keys[:-1]:
            parent = parent.get(key) if isinstance(parent, dict) else None
        value = parent.get(keys[-1]) if isinstance(parent, dict) else None
        if (
            isinstance(value, str)
            and not value.startswith("builtin:")
            and value != PLATE_ENVIRONMENT
        ):
            parent[keys[-1]] = os.path.relpath(base.resolve_input(value), folder)
    child = _plain(document)
    del child["extends"]
    return _laid_over(base_data, child)


def _laid_over(base: Any, top: Any) -> Any:
    """`top` laid over `base`: mappings merged key by key, anything else `top`'s."""
    if isinstance(base, dict) and isinstance(top, dict):
        return {**base, **{key: _laid_over(base.get(key), value) for key, value in top.items()}}
    return top


def with_overrides(
    scene: Scene,
    overrides: dict[str, Any] | None = None,
    /,
    *,
    where: str = "overrides",
    **sections: Any,
) -> Scene:
    """The scene with keys changed, validated as a scene file is.

    Parameters
    ----------
    overrides : dict
        Keys by their dotted names (``{"render.spp": 16}``, as ``--set`` gives them), or nested
        as in the file (``{"render": {"spp": 16}}``): a dict given for a section changes the
        keys it names and keeps the others; for any other key it is the key's new value.
    where : str
        What errors name as the overrides' source (the command line's is ``command line``).
    **sections
        The same, by top-level key: ``with_overrides(scene, seed=9, render={"spp": 16})``.

    Raises
    ------
    SceneError
        An unknown key, or a value the scene refuses, naming the key.
    """
    data = scene.model_dump()
    changes = _dotted({**(overrides or {}), **sections}, data)
    if not changes:
        return scene
    for dotted, value in changes.items():
        node: Any = data
        *parents, leaf = dotted.split(".")
        for part in parents:
            node = node.get(part) if isinstance(node, dict) else None
        if not isinstance(node, dict) or leaf not in node:
            raise SceneError(
                "unknown key (check its spelling and level)",
                where,
                key=key_path(tuple(dotted.split("."))),
            )
        node[leaf] = value
    try:
        updated = Scene.model_validate({**data, "source": scene.source})
    except ValidationError as error:
        raise _scene_error(error, {}, where) from None
    _check(updated, {}, where)
    updated.locate_overrides(scene, {tuple(dotted.split(".")) for dotted in changes}, where)
    return updated


def _dotted(overrides: dict[str, Any], data: Any, prefix: str = "") -> dict[str, Any]:
    """`overrides` by dotted names: a dict given where `data` (the scene as a dict) holds a
    section is that section's keys."""
    dotted: dict[str, Any] = {}
    for key, value in overrides.items():
        name = f"{prefix}{key}"
        section = data.get(key) if isinstance(data, dict) and "." not in key else None
        if isinstance(value, dict) and isinstance(section, dict):
            dotted.update(_dotted(value, section, f"{name}."))
        else:
            dotted[name] = value
    return dotted


def parse_value(text: str) -> Any:
    """A command-line value read as YAML: ``0.1`` a float, ``[640, 360]`` a list, ``a`` a string."""
    try:
        return _plain(_yaml_document(text))
    except MarkedYAMLError as error:
        raise SceneError(
            f"{quoted(text)} is not a YAML value: {_yaml_problem(error, prefix='')}",
            "command line",
        ) from None


def _read_scene_file(path: Path) -> str:
    """The text of a scene file: a regular file of at most `MAX_SCENE_BYTES`, UTF-8."""
    where = str(path)
    try:
        # O_NONBLOCK: opening a FIFO must not wait for a writer before it can be refused
        handle = os.open(path, os.O_RDONLY | os.O_NONBLOCK)
    except (OSError, ValueError) as error:
        raise SceneError(f"cannot read the scene file: {os_reason(error)}", source=where) from None
    try:
        kind = file_kind(os.fstat(handle).st_mode)
        data = b"" if kind else _read_at_most(handle, MAX_SCENE_BYTES + 1)
    except OSError as error:
        raise SceneError(f"cannot read the scene file: {os_reason(error)}", source=where) from None
    finally:
        os.close(handle)
    if kind:
        raise SceneError(
            f"cannot read the scene file: it is {kind}, not a regular file", source=where
        )
    if len(data) > MAX_SCENE_BYTES:
        raise SceneError(
            f"the scene file is larger than {MAX_SCENE_BYTES // 1024} KiB, the most that is read "
            "(for many bubbles use bubbles.random)",
            source=where,
        )
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as error:
        raise SceneError(
            f"cannot read the scene file: not UTF-8 text (byte {error.start})", source=where
        ) from None


def _read_at_most(handle: int, size: int) -> bytes:
    """The first `size` bytes of an open file, or all of a shorter one."""
    chunks = []
    while size > 0:
        chunk = os.read(handle, size)
        if not chunk:
            break
        chunks.append(chunk)
        size -= len(chunk)
    return b"".join(chunks)


class _LimitError(MarkedYAMLError):
    """A YAML document refused for its size or shape, not for its syntax."""


class _GuardedParser(RoundTripParser):
    """ruamel's parser, counting as the composer takes each event: a document nested deeper
    than `MAX_DEPTH`, holding more than `MAX_NODES` values once its aliases are expanded, or an
    alias inside its own anchor (a structure that contains itself) is refused at that event,
    before the composer recurses into it or `_plain` copies it."""

    def __init__(self, loader: Any) -> None:
        super().__init__(loader)
        self._open: list[tuple[str | None, int]] = []  # (anchor, values before it) per level
        self._sizes: dict[str, int] = {}  # values an alias of each anchor brings in
        self._values = 0

    def get_event(self) -> Any:
        event = super().get_event()
        if isinstance(event, CollectionEndEvent):
            anchor, before = self._open.pop()
            if anchor is not None:
                self._sizes[anchor] = self._values - before
        elif isinstance(event, AliasEvent):
            if any(anchor == event.anchor for anchor, _ in self._open):
                raise _LimitError(
                    problem=f"alias *{event.anchor} lies inside its own anchor: a structure "
                    "cannot contain itself",
                    problem_mark=event.start_mark,
                )
            self._add(self._sizes.get(event.anchor, 0), event)
        elif isinstance(event, CollectionStartEvent):
            if len(self._open) == MAX_DEPTH:
                raise _LimitError(
                    problem=f"nested deeper than {MAX_DEPTH} levels",
                    problem_mark=event.start_mark,
                )
            self._open.append((event.anchor, self._values))
            self._add(1, event)
        elif isinstance(event, ScalarEvent):
            if event.anchor is not None:
                self._sizes[event.anchor] = 1
            self._add(1, event)
        return event

    def _add(self, values: int, event: Any) -> None:
        self._values += values
        if self._values > MAX_NODES:
            raise _LimitError(
                problem=f"holds more than {MAX_NODES} values once its aliases are expanded",
                problem_mark=event.start_mark,
            )


class _GuardedConstructor(RoundTripConstructor):
    """ruamel's constructor, turning a scalar that Python cannot convert (``0x_``, ``!!int a``,
    an integer of 5000 digits) into a YAML error at its place instead of a bare exception."""

    def construct_object(self, node: Any, deep: bool = False) -> Any:
        try:
            return super().construct_object(node, deep=deep)
        except (ArithmeticError, LookupError, TypeError, ValueError):
            kind = str(node.tag).rpartition(":")[2]
            raise ConstructorError(
                problem=f"cannot read {quoted(str(node.value))} as {kind}",
                problem_mark=node.start_mark,
            ) from None


def _yaml_document(text: str) -> Any:
    """`text` as ruamel's round-trip document, guarded (`_GuardedParser`, `_GuardedConstructor`).

    Raises
    ------
    MarkedYAMLError
        For text that is not YAML, or that a guard refuses.
    """
    yaml = YAML(typ="rt")
    yaml.Parser = _GuardedParser
    yaml.Constructor = _GuardedConstructor
    # ruamel warns of a reused anchor or a YAML 1.1 float on stderr, lines of their own that the
    # one line of a refusal would drown in; both are valid YAML
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            return yaml.load(text)
        except ReaderError as error:  # a control character: ruamel gives an index, no mark
            start = text.rfind("\n", 0, error.position) + 1
            line = text.count("\n", 0, error.position)
            raise MarkedYAMLError(
                problem=str(error).splitlines()[0],
                problem_mark=StreamMark("", error.position, line, error.position - start),
            ) from None
        except AssertionError as error:  # ruamel asserts on a %YAML version it cannot read
            raise MarkedYAMLError(
                problem=str(error), problem_mark=StreamMark("", 0, 0, 0)
            ) from None


def _yaml_problem(error: MarkedYAMLError, prefix: str = "not valid YAML: ") -> str:
    """What ruamel says is wrong, on one line."""
    if isinstance(error, _LimitError):
        prefix = ""
    return one_line(prefix + str(error.problem or error.context))


def _mark_position(error: MarkedYAMLError) -> tuple[int, int]:
    mark = error.problem_mark or error.context_mark
    return (mark.line + 1, mark.column + 1) if mark else (0, 0)


def _plain(node: Any) -> Any:
    """ruamel's round-trip containers as plain dicts and lists (pydantic wants those)."""
    if isinstance(node, dict):
        return {key: _plain(value) for key, value in node.items()}
    if isinstance(node, list):
        return [_plain(value) for value in node]
    return node


def key_path(loc: tuple[Any, ...]) -> str:
    """A pydantic location as a key's name: ``bubbles.placed[3].center``."""
    path = ""
    for part in loc:
        if isinstance(part, int):
            path += f"[{part}]"
            continue
        text = str(part)
        if not text.isprintable() or len(text) > 40:
            text = quoted(text)
        path += f".{text}" if path else text
    return path


def _position(document: Any, loc: tuple[Any, ...], key: bool = False) -> tuple[int, int]:
    """1-based line and column of the deepest node of `loc` that the document places (of the
    last part's key when `key`). A key brought in by a merge (``<<: *base``) has no place of
    its own in its mapping: the nearest place above it is given."""
    node: Any = document
    line = col = 1 if document else 0
    for index, part in enumerate(loc):
        try:
            if isinstance(node, CommentedMap):
                on_key = node[part] is None or (key and index == len(loc) - 1)
                place = node.lc.key(part) if on_key else node.lc.value(part)
            elif isinstance(node, CommentedSeq) and isinstance(part, int):
                place = node.lc.item(part)
            else:
                break
            line, col = place[0] + 1, place[1] + 1  # a merged key's place is None
            node = node[part]
        except (AttributeError, IndexError, KeyError, TypeError):
            break
    return line, col


def _places(document: Any) -> dict[tuple[str | int, ...], tuple[int, int]]:
    """The 1-based line and column of every key and item the document places, by its path, as
    `_position` finds each: a mapping's value (or its key, where the value is empty), a
    sequence's item; a key brought in by a merge has none."""
    places: dict[tuple[str | int, ...], tuple[int, int]] = {}
    pending: list[tuple[tuple[str | int, ...], Any]] = [((), document)]
    while pending:
        path, node = pending.pop()
        if not isinstance(node, CommentedMap | CommentedSeq):
            continue
        for part in node if isinstance(node, CommentedMap) else range(len(node)):
            place = _place(node, part)
            if place is not None:
                places[(*path, part)] = place
            pending.append(((*path, part), node[part]))
    return places


def _place(node: CommentedMap | CommentedSeq, part: Any) -> tuple[int, int] | None:
    """The 1-based line and column of `part` of `node` (a value, or a key whose value is
    empty; an item), None where it has none (a merged key)."""
    try:
        if isinstance(node, CommentedMap):
            place = node.lc.key(part) if node[part] is None else node.lc.value(part)
        else:
            place = node.lc.item(part)
    except (AttributeError, IndexError, KeyError, TypeError):
        return None
    return None if place is None else (place[0] + 1, place[1] + 1)


def _scene_error(error: ValidationError, document: Any, name: str) -> SceneError:
    """pydantic's first error as a `SceneError` at its place in `document` (when it has one)."""
    first = error.errors()[0]
    loc = tuple(part for part in first["loc"] if not isinstance(part, str) or "[" not in part)
    if first["type"] == "extra_forbidden":
        line, col = _position(document, loc, key=True)
        return SceneError(
            "unknown key (check its spelling and level)", name, line, col, key_path(loc)
        )
    message = first["msg"].removeprefix("Value error, ")
    line, col = _position(document, loc)
    return SceneError(message, name, line, col, key_path(loc))


def _check(scene: Scene, document: Any, name: str) -> None:
    """The checks that span keys, cheapest first (those against the machine are
    `preflight.check_machine`'s)."""
    _check_in_water(scene, document, name)
    _check_world(scene, document, name)
    _check_rotation(scene, document, name)
    _check_output(scene, document, name)


def _check_world(scene: Scene, document: Any, name: str) -> None:
    """Refuse the water's own motion, obstacles and a rest at the surface in paper mode: the
    first and the last are in metres and seconds, where the paper's units are its own per step,
    and the paper's bubbles meet nothing."""
    if scene.simulation.mode != "paper":
        return
    flow = scene.world.flow
    spec = scene.bubbles
    problems: list[tuple[tuple[str | int, ...], str]] = []
    if flow.moves:
        problems.append((("world", "flow"), "the water's motion is in metres per second"))
    if scene.world.obstacles:
        problems.append((("world", "obstacles"), "an obstacle is a solid in metres"))
    problems += [
        (("bubbles", "placed", index, "center"), "a centre in depth is the third dimension's")
        for index, bubble in enumerate(spec.placed or [])
        if len(bubble.center) == 3
    ]
    if spec.random is not None and any(spec.random.z):
        problems.append((("bubbles", "random", "z"), "a crowd in depth is the third dimension's"))
    if scene.simulation.surface_lifetime > 0:
        rest = "a rest at the surface is in seconds"
        problems.append((("simulation", "surface_lifetime"), rest))
    if problems:
        loc, problem = problems[0]
        line, col = _position(document, loc)
        message = f"{problem}: it needs simulation.mode: realistic"
        raise SceneError(message, name, line, col, key_path(loc))


def _check_rotation(scene: Scene, document: Any, name: str) -> None:
    """Refuse a rotation of light laid out from the camera's view (`plate`, and `daylight` over
    a plate: the mode's default included); daylight over the built-in plate is the built-in
    sky, fixed in the world, which turns."""
    image = scene.environment_image
    laid_out = image == PLATE_ENVIRONMENT or (
        image == DAYLIGHT_ENVIRONMENT and scene.render.background != BUILTIN_BACKGROUND
    )
    if laid_out and scene.render.environment.rotation:
        given = "" if scene.render.environment.image is not None else " (the mode's default)"
        line, col = _position(document, ("render", "environment", "rotation"))
        raise SceneError(
            f"rotation turns an image environment; {image!r}{given} light is laid out from the "
            "camera's view and cannot turn: leave rotation out (daylight turns with sun_azimuth)",
            name,
            line,
            col,
            "render.environment.rotation",
        )


def _check_in_water(scene: Scene, document: Any, name: str) -> None:
    """Refuse bubbles that start outside the water column, and sources outside it, pointing at
    the first one."""
    bottom, surface = scene.simulation.bottom, scene.simulation.surface
    water = f"(simulation.bottom {bottom} to simulation.surface {surface})"
    spec = scene.bubbles
    outside: list[tuple[tuple[str | int, ...], str]] = [
        (("bubbles", "placed", index, "center"), f"centre height {bubble.center[1]} is outside")
        for index, bubble in enumerate(spec.placed or [])
        if not bottom <= bubble.center[1] < surface
    ]
    if spec.random is not None and not (
        bottom <= spec.random.region[0][1] <= spec.random.region[1][1] < surface
    ):
        outside.append((("bubbles", "random", "region"), "the region must lie inside"))
    for index, source in enumerate(spec.sources):
        half = source.size[1] / 2 if source.shape == "box" and source.size else 0.0
        if not bottom <= source.center[1] - half <= source.center[1] + half < surface:
            outside.append((("bubbles", "sources", index, "center"), "the source must lie inside"))
    if outside:
        loc, problem = outside[0]
        line, col = _position(document, loc)
        raise SceneError(f"{problem} the water {water}", name, line, col, key_path(loc))


def _check_output(scene: Scene, document: Any, name: str) -> None:
    """Refuse an output name whose files' names, the widest frame number in, are too long."""
    widest = expand_template(scene.output.name, scene.frames.count)
    file_name = f"{widest.rpartition('/')[2]}.{max(scene.output.formats, key=len)}"
    size = len(file_name.encode("utf-8"))
    if size > MAX_FILE_NAME_BYTES:
        line, col = _position(document, ("output", "name"))
        raise SceneError(
            f"makes file names of {size} bytes ({quoted(file_name)}), the most is "
            f"{MAX_FILE_NAME_BYTES}",
            name,
            line,
            col,
            "output.name",
        )
