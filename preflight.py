"""What a run needs before anything is written: the scene against this machine (its images
decoded, memory, colour spaces), the outputs against the inputs and the output folder.

`check_machine` is the scene's part, `preflight` the run's; `pipeline.prepare` calls both
before a run writes its first byte, so that a refusal is one line and leaves nothing behind.
"""

from __future__ import annotations

import errno
import os
import shutil
import sys
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import TYPE_CHECKING

from bubble_render import budget
from bubble_render.errors import (
    OutputError,
    RenderError,
    SceneError,
    file_kind,
    one_line,
    os_reason,
    quoted,
)
from bubble_render.frames import has_frame_number
from bubble_render.output import frame_paths, usd_path
from bubble_render.scene import (
    BUILTIN_BACKGROUND,
    DAYLIGHT_ENVIRONMENT,
    MAX_INTENSITY,
    PLAIN_DISPLAY,
    PLATE_ENVIRONMENT,
    Scene,
)

if TYPE_CHECKING:
    from bubble_render.pipeline import Stage
    from bubble_render.render.camera import FrameCamera

__all__ = [
    "MAX_IMAGE_VALUES",
    "check_machine",
    "check_render",
    "image_problem",
    "preflight",
]

#: values an image may hold (width x height x channels, decoded as float32: 1.6 GB), checked
#: from its header before it is decoded: 100 megapixels of RGBA
MAX_IMAGE_VALUES = 400_000_000


def check_machine(scene: Scene) -> None:
    """Refuse a scene this machine cannot run, naming the key and its place in the scene file:
    more memory than it has (`budget.estimate`), a display, view or colour space its
    OpenColorIO config lacks, an image (plate, plate sequence, environment, STMap) that is
    missing or does not decode, an obstacle that is not a closed mesh or holds a bubble, a
    velocity grid that is not one."""
    _check_budget(scene)
    _check_config()
    _check_display(scene)
    _check_colorspace(scene)
    _check_images(scene)
    _check_obstacles(scene)
    _check_flow_grid(scene)


def _check_flow_grid(scene: Scene) -> None:
    """Refuse a velocity grid file (`world.flow.grid`) that is not a readable `.npy` grid."""
    if scene.world.flow.grid is not None:
        from bubble_render.sim.simulate import scene_flow_grid

        scene_flow_grid(scene)


def _check_obstacles(scene: Scene) -> None:
    """Refuse an obstacle file that is not a readable, closed mesh, and a bubble placed or a
    source set inside an obstacle (it could never leave)."""
    if not scene.world.obstacles:
        return
    import numpy as np

    from bubble_render.sim.simulate import scene_obstacles

    obstacles = scene_obstacles(scene)
    assert obstacles is not None
    spec = scene.bubbles
    starts: list[tuple[tuple[str | int, ...], tuple[float, ...]]] = [
        (("bubbles", "placed", index, "center"), (*bubble.center, 0.0)[:3])
        for index, bubble in enumerate(spec.placed or [])
    ]
    starts += [
        (("bubbles", "sources", index, "center"), (*source.center, 0.0))
        for index, source in enumerate(spec.sources)
    ]
    if not starts:
        return
    inside = obstacles.inside(np.array([point for _, point in starts], dtype=np.float64))
    if inside.any():
        from bubble_render.scene_file import key_path

        loc, point = starts[int(np.argmax(inside))]
        source, line, col = scene.where(loc)
        message = f"{list(point)} lies inside an obstacle (world.obstacles): it could never leave"
        raise SceneError(message, source, line, col, key_path(loc))


def _refusal(scene: Scene, loc: tuple[str, ...], message: str) -> SceneError:
    """A `SceneError` at `loc`'s place in the scene (`Scene.where`)."""
    source, line, col = scene.where(loc)
    return SceneError(message, source, line, col, ".".join(loc))


def preflight(
    scene: Scene,
    frames: list[int],
    stage: Stage,
    cameras: dict[int, FrameCamera] | None = None,
    lenses: list[FrameCamera] | None = None,
) -> None:
    """Refuse, before anything is written, a run whose outputs cannot be written or would
    overwrite an input, or that needs what this machine lacks; `cameras` are the run's
    frames' (and their neighbours'), `lenses` one camera for each lens of the whole shot
    (`render.camera.shot_lenses`: what a lens model is checked against, whichever frames a run
    renders).

    Raises
    ------
    SceneError
        An output that is one of the run's inputs (the scene file, a plate, an environment
        image, a simulation file ``--stage render`` reads), or that lies outside the output
        folder (through a link).
    OutputError
        An output folder that is not a folder, cannot be created or written, or has no room
        for one frame.
    RenderError
        ``render.denoise`` or ``output.usd`` without its package.
    """
    if stage.checks_inputs is not None:
        stage.checks_inputs(scene, frames)
    outputs = _outputs(scene, frames, stage)
    inputs = _inputs(scene, frames, stage)
    directory = Path(scene.output.directory)
    inside = os.path.realpath(directory)
    where = scene.source_name
    for path in outputs:
        real = os.path.realpath(path)
        if real in inputs:
            raise SceneError(
                f"{str(path)!r} is an output of this run and one of its inputs ({inputs[real]}): "
                "choose another output.directory or output.name",
                source=where,
                key="output",
            )
        if path.is_dir():
            raise OutputError(f"cannot write {str(path)!r}: a folder is in the way")
        if os.path.commonpath([inside, real]) != inside:
            raise SceneError(
                f"{str(path)!r} leads outside the output folder (to {real!r})",
                source=where,
                key="output",
            )
    if stage.renders:
        check_render(scene, cameras)
    if stage.renders and scene.output.distortion is not None:
        _check_distortion(scene, cameras, lenses)
    if stage.renders and scene.output.usd:
        from bubble_render.sim.usd import check_usd

        try:
            check_usd()
        except ImportError as error:
            raise RenderError(str(error)) from None
    _check_writable(directory, _frame_bytes(scene, stage))  # last: its probe touches the folder


def check_render(scene: Scene, cameras: dict[int, FrameCamera] | None) -> None:
    """Refuse water too deep for each camera's view, and a denoiser this machine lacks."""
    if cameras is not None:
        from bubble_render.render.shot import canvas_scene, widened
        from bubble_render.render.water import check_water

        # each frame's camera over the canvas the renderer will have (the overscan's)
        for camera in set(cameras.values()):
            check_water(canvas_scene(scene), widened(camera, scene))
    if scene.render.denoise:
        from bubble_render.render.images import check_denoiser

        check_denoiser()


def _check_distortion(
    scene: Scene, cameras: dict[int, FrameCamera] | None, lenses: list[FrameCamera] | None
) -> None:
    """Refuse a lens model that no point of the frame comes from somewhere, or that folds the
    frame over itself (`distortion.check_model`), with the camera's field of view (frame 1's
    of `cameras`, the default framing's without), or that a shot's zoom (`lenses`) would apply
    at focal lengths it was not made for."""
    from bubble_render.render.distortion import check_model
    from bubble_render.scene import DEFAULT_FOV

    distortion = scene.output.distortion
    assert distortion is not None
    if distortion.stmap is not None:
        return
    fov = cameras[1].fov if cameras is not None else DEFAULT_FOV
    fovs = {camera.fov for camera in (lenses or (cameras or {}).values())}
    if len(fovs) > 1:
        raise SceneError(
            f"a lens model's coefficients hold for one focal length, and the shot zooms (a field "
            f"of view of {min(fovs):.4g} to {max(fovs):.4g} degrees): give an STMap, or hold "
            "the lens",
            source=scene.source_name,
            key="output.distortion",
        )
    problem = check_model(distortion.coefficients, *scene.render.resolution, fov)
    if problem:
        raise SceneError(
            problem,
            source=scene.source_name,
            key="output.distortion",
        )


def _outputs(scene: Scene, frames: list[int], stage: Stage) -> list[Path]:
    directory = Path(scene.output.directory)
    if stage.whole_run:
        return [directory / relative for relative in stage.run_files]
    kinds = {"sim"} if stage.records else set()
    if stage.renders:
        kinds |= {*scene.output.formats, *(f"distorted {f}" for f in scene.output.formats), "mesh"}
    usd_file = [usd_path(scene)] if scene.output.usd and stage.renders else []
    return usd_file + [
        path
        for frame in frames
        for kind, path in frame_paths(scene, frame).items()
        if kind in kinds
    ]


def _inputs(scene: Scene, frames: list[int], stage: Stage) -> dict[str, str]:
    """The run's input files, by their real path: what each is."""
    inputs = {}
    if scene.source is not None:
        inputs[os.path.realpath(scene.source)] = "the scene file"
    camera, distortion = scene.render.camera, scene.output.distortion
    images = {
        "the environment": scene.environment_image,
        "the camera track": camera.track if camera is not None else None,
        "the distortion STMap": distortion.stmap if distortion is not None else None,
    }
    for what, image in images.items():
        made = image in (PLATE_ENVIRONMENT, DAYLIGHT_ENVIRONMENT)
        if image is not None and not image.startswith("builtin:") and not made:
            inputs[os.path.realpath(scene.resolve_input(image))] = what
    if scene.render.background != BUILTIN_BACKGROUND:
        for frame in range(1, scene.frames.count + 1):
            inputs[os.path.realpath(scene.plate_file(frame))] = "the plate"
    if stage.reads_records:
        for frame in frames:
            inputs[os.path.realpath(frame_paths(scene, frame)["sim"])] = "a simulation file"
    return inputs


def _frame_bytes(scene: Scene, stage: Stage) -> int:
    """An upper bound on one frame's files: uncompressed images (half RGBA and colour passes
    and float32 layers in the EXR over the canvas, overscan and all, 8-bit RGBA PNG), twice
    with `output.distortion`, no meshes (their size follows the bubbles)."""
    if not stage.renders:
        return 1 << 20
    width, height = scene.canvas_size
    copies = 2 if scene.output.distortion is not None else 1
    return copies * width * height * (10 * 2 + 20 * 4 + 4)


def _check_writable(directory: Path, needed: int) -> None:
    """The output folder (or, while it does not exist, the folder it would be made in) is a
    folder that takes files and has `needed` bytes free. Nothing is left behind: a folder that
    is not there yet is made by the first file written into it."""
    existing = directory
    while not os.path.lexists(existing) and existing != existing.parent:
        existing = existing.parent
    try:
        if not existing.is_dir():
            raise NotADirectoryError(errno.ENOTDIR, f"{str(existing)!r} is not a folder")
        if existing == directory:
            probe, name = tempfile.mkstemp(prefix=".bubble-render-probe.", dir=directory)
            os.close(probe)
            os.unlink(name)
        elif not os.access(existing, os.W_OK | os.X_OK):
            raise PermissionError(errno.EACCES, f"{str(existing)!r} cannot be written")
        free = shutil.disk_usage(existing).free
    except OSError as error:
        raise OutputError(f"cannot write {str(directory)!r}: {error.strerror or error}") from None
    if free < needed:
        raise OutputError(
            f"cannot write {str(directory)!r}: {free >> 20} MB free, a frame needs up to "
            f"{needed >> 20} MB"
        )


def _check_budget(scene: Scene) -> None:
    """Refuse a scene whose estimated memory (`budget.estimate`) exceeds the machine's."""
    have = budget.physical_memory()
    need = budget.estimate(scene)
    if have is None or need.bytes <= have:
        return
    part = need.largest
    raise _refusal(
        scene,
        part.key,
        f"needs about {budget.size_text(need.bytes)} of memory, this machine has "
        f"{budget.size_text(have)}: {part.advice} ({part.what}: {budget.size_text(part.bytes)})",
    )


#: the largest OpenColorIO config read from ``$OCIO`` (the ACES configs are some 100 KB)
MAX_CONFIG_BYTES = 16 << 20


def _check_config() -> None:
    """Refuse an ``$OCIO`` that names no config file (a FIFO, a folder, a device, a file larger
    than `MAX_CONFIG_BYTES`), before OpenColorIO reads it: it would wait on a FIFO for ever.
    A built-in config's name (``ocio://...``) is OpenColorIO's own to check."""
    config = os.environ.get("OCIO", "")
    if not config or config.startswith("ocio://"):
        return
    try:
        status = os.stat(config)
        problem = file_kind(status.st_mode)
        if not problem and status.st_size > MAX_CONFIG_BYTES:
            problem = f"{status.st_size >> 20} MB, more than any config"
    except OSError as error:
        problem = os_reason(error)
    if problem:
        raise SceneError(
            f"$OCIO names {quoted(config, 80)}, which is not an OpenColorIO config: {problem}",
            source="environment",
            key="OCIO",
        )


def _check_display(scene: Scene) -> None:
    """Refuse an OpenColorIO display or view that the config (``$OCIO`` or built-in) lacks, the
    mode's default one included."""
    transform = scene.display_transform
    if transform is None:
        return
    named = dict(zip(("display", "view"), transform, strict=True))
    for key, value in named.items():
        try:
            value.encode("utf-8")
        except UnicodeEncodeError:  # a lone surrogate, which OpenColorIO's binding refuses
            raise _refusal(scene, ("output", key), "is not valid UTF-8 text") from None
    import OpenImageIO as oiio

    config = oiio.ColorConfig()
    display, view = transform
    choices = {
        "display": (display, "a display of the OpenColorIO config", config.getDisplayNames()),
        "view": (view, f"a view of {display!r}", config.getViewNames(display)),
    }
    for key, (value, what, allowed) in choices.items():
        if value not in allowed:
            listed = ", ".join(repr(choice) for choice in allowed)
            given = "" if getattr(scene.output, key) is not None else " (the mode's default)"
            message = (
                f"{quoted(str(value))}{given} is not {what}, must be one of {listed}, or "
                f"display {PLAIN_DISPLAY!r} for the plain sRGB curve"
            )
            raise _refusal(scene, ("output", key), message)


def _check_colorspace(scene: Scene) -> None:
    """Refuse a working colour space that the OpenColorIO config in use does not name."""
    from bubble_render.errors import RenderError
    from bubble_render.render.colour import colour_space

    try:
        colour_space(scene.output.colorspace)
    except RenderError as error:
        message = str(error).partition(": ")[2]
        raise _refusal(scene, ("output", "colorspace"), message) from None


def _check_images(scene: Scene) -> None:
    """Refuse a plate or environment image that is missing or unusable, naming the file."""
    images = {
        ("render", "background"): scene.render.background,
        ("render", "environment", "image"): scene.render.environment.image,
    }
    for loc, image in images.items():
        if image is None or image == BUILTIN_BACKGROUND:
            continue
        if loc[-1] == "image" and image in (PLATE_ENVIRONMENT, DAYLIGHT_ENVIRONMENT):
            continue
        if image.startswith("builtin:"):
            problem = f"unknown built-in image {quoted(image)}, must be {BUILTIN_BACKGROUND!r}"
        elif loc[-1] == "background" and has_frame_number(image):
            problem = _sequence_problem(scene)
        else:
            problem = image_problem(scene.resolve_input(image))
        if problem:
            raise _refusal(scene, loc, problem)
    distortion = scene.output.distortion
    if distortion is not None and distortion.stmap is not None:
        problem = _stmap_problem(scene.resolve_input(distortion.stmap), scene.render.resolution)
        if problem:
            raise _refusal(scene, ("output", "distortion", "stmap"), problem)


def _stmap_problem(path: Path, size: tuple[int, int]) -> str:
    """Why `path` cannot serve as the distortion STMap of a `size` frame, or '' when it can."""
    import OpenImageIO as oiio

    problem = image_problem(path)
    if problem:
        return problem
    spec = oiio.ImageBuf(str(path)).spec()
    if (spec.width, spec.height) != tuple(size) or spec.nchannels < 2:
        return (
            f"STMap {quoted(str(path), limit=200)} is {spec.width}x{spec.height} of "
            f"{spec.nchannels} channels: it must be the frame's size, {size[0]}x{size[1]}, with "
            "u and v in its first two"
        )
    return ""


def _sequence_problem(scene: Scene) -> str:
    """Why the plate sequence cannot serve every frame of the scene, or '' when it can: each
    frame's file as `image_problem` checks it, all of one size."""
    import OpenImageIO as oiio

    first_size: tuple[int, int] | None = None
    for frame in range(1, scene.frames.count + 1):
        path = scene.plate_file(frame)
        problem = image_problem(path)
        if problem:
            return f"frame {frame}'s plate (shot frame {scene.shot_frame(frame)}): {problem}"
        with _quiet_stderr():
            image = oiio.ImageInput.open(str(path))
            assert image is not None, "image_problem opened it"
            size = (image.spec().width, image.spec().height)
            image.close()
        first_size = first_size or size
        if size != first_size:
            return (
                f"frame {frame}'s plate {quoted(str(path), limit=200)} is {size[0]}x{size[1]} "
                f"pixels, frame 1's {first_size[0]}x{first_size[1]}: a plate sequence is of one "
                "size"
            )
    return ""


def image_problem(path: Path) -> str:
    """Why `path` cannot serve as a plate or an environment, or '' when it can.

    It must be a regular file that OpenImageIO opens, of at most `MAX_IMAGE_VALUES` by its
    header, and that decodes whole (a truncated JPEG decodes, grey where the data ran out,
    with only a warning) into finite pixels.
    """
    import numpy as np
    import OpenImageIO as oiio

    shown = quoted(str(path), limit=200)
    try:
        kind = file_kind(path.stat().st_mode)
    except FileNotFoundError:
        return f"image {shown} does not exist"
    except OSError as error:
        return f"image {shown} cannot be read: {os_reason(error)}"
    if kind:
        return f"image {shown} is {kind}, not a regular file"
    with _quiet_stderr():
        image = oiio.ImageInput.open(str(path))
        if image is None:
            return f"image {shown} is not readable: {one_line(oiio.geterror())}"
        try:
            spec = image.spec()
            values = spec.width * spec.height * max(spec.depth, 1) * spec.nchannels
            if values > MAX_IMAGE_VALUES:
                return (
                    f"image {shown} is {spec.width}x{spec.height} pixels of {spec.nchannels} "
                    f"channels, {values / 1e6:.0f} million values: an image may hold at most "
                    f"{MAX_IMAGE_VALUES / 1e6:g} million ({MAX_IMAGE_VALUES / 4e6:g} megapixels "
                    "of RGBA)"
                )
            if spec.deep:
                return f"image {shown} is a deep image: plates and environments are flat"
            pixels = image.read_image(0, 0, 0, spec.nchannels, "float")
            damage = image.geterror()
        finally:
            image.close()
    if pixels is None or damage:
        reason = one_line(damage.splitlines()[0]) if damage else "no pixels"
        return f"image {shown} is truncated or damaged: {reason}"
    if not np.isfinite(pixels).all():
        return f"image {shown} has non-finite pixels (NaN or infinity)"
    largest = float(np.abs(pixels).max()) if pixels.size else 0.0
    if largest > MAX_INTENSITY:
        return (
            f"image {shown} has values up to {largest:.3g}: a plate or an environment holds at "
            f"most {MAX_INTENSITY:g} (times the scene's intensities and exposure, more would "
            "overflow the renderer's single precision)"
        )
    return ""


@contextmanager
def _quiet_stderr() -> Iterator[None]:
    """File descriptor 2 silenced: libpng prints a line of its own there about a damaged file,
    and the one line of the refusal already names the file and what is wrong with it."""
    sys.stderr.flush()
    saved = os.dup(2)
    silent = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(silent, 2)
        yield
    finally:
        os.dup2(saved, 2)
        os.close(saved)
        os.close(silent)
