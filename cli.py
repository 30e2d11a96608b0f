"""``bubble-render SCENE.yaml``: the only place that parses arguments and prints.

Exit codes: 0 when every requested frame was written, 2 for bad input (scene file, flags,
simulation files, an output that is an input), 1 for any other failure, 130 after SIGINT, 143
after SIGTERM and 129 after SIGHUP (a closed terminal). Progress is a bar on a terminal and one
flushed line per frame otherwise (``FRAME 12 DONE 1.84s renders/bubbles.0012.exr``, or ``FRAME
12 SKIPPED (up to date) ...`` for a frame the manifest has whole), which render farms can match;
``--progress`` adds the percentage in Open Job Description's or Tractor's syntax after each.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import os
import signal
import sys
import threading
import time
import traceback
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from bubble_render import __version__, stopping
from bubble_render.errors import BubbleRenderError, SceneError, shortened
from bubble_render.frames import parse_frame_range

#: the signals that stop a run (exit code 128 + the signal: 130, 143 and 129)
STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)
#: what follows each FRAME line (``--progress``): the percentage done, in a farm's own syntax
PROGRESS_FORMATS = {
    "frames": None,
    "openjd": "openjd_progress: {percent:.1f}",
    "tractor": "TR_PROGRESS {percent:.0f}%",
}


def _resolution(text: str) -> tuple[int, int]:
    width, sep, height = text.lower().partition("x")
    if not sep or not width.isdigit() or not height.isdigit():
        raise argparse.ArgumentTypeError(f"{text!r} is not WIDTHxHEIGHT, e.g. 640x360")
    return int(width), int(height)


def _positive(text: str) -> int:
    if not text.isdigit() or int(text) < 1:
        raise argparse.ArgumentTypeError(f"{text[:40]!r} is not a positive whole number")
    return int(text)


def _workers(text: str) -> int:
    """A count of worker processes: at most this machine's cores, past which a worker renders
    no faster and each costs its own Mitsuba scene's memory."""
    count, cores = _positive(text), os.cpu_count() or 1
    if count > cores:
        raise argparse.ArgumentTypeError(f"{count} is more than this machine's {cores} cores")
    return count


def _address(text: str) -> str:
    if not text.strip():
        raise argparse.ArgumentTypeError("is empty: give tcp://HOST:PORT or a scheduler file")
    return text


def _noise(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        value = float("nan")
    if not 0 < value <= 1:
        raise argparse.ArgumentTypeError(f"{text[:40]!r} is not a number above 0, at most 1")
    return value


def _seed(text: str) -> int:
    if not text.isdigit() or len(text) > 19:
        raise argparse.ArgumentTypeError(f"{text[:40]!r} is not a whole number from 0 to 2^63")
    return int(text)


def _directory(text: str) -> Path:
    if not text.strip():
        raise argparse.ArgumentTypeError("an empty folder name would write into this folder")
    return Path(text)


class _Parser(argparse.ArgumentParser):
    """argparse that refuses a flag in one line (its usage stays behind ``--help``)."""

    def error(self, message: str):
        self.exit(2, f"{self.prog}: error: {message}\n")


def build_parser() -> argparse.ArgumentParser:
    from bubble_render.scene import VARIANTS
    from bubble_render.stages import STAGES

    parser = _Parser(
        prog="bubble-render",
        description="Simulate rising, coalescing air bubbles (NDgBCA) and render them over an "
        "underwater plate into EXR/PNG frame sequences.",
    )
    parser.add_argument("scene", type=Path, help="scene file (YAML, version 1)")
    parser.add_argument(
        "--frames",
        help="frames to render: 1-48, 1-48x2 (every 2nd), 5,7,9 or a mix (default: all)",
    )
    parser.add_argument(
        "--stage",
        choices=list(STAGES),
        default="all",
        help="all (default): simulate and render; sim: simulate only, writing "
        "sim/frame.####.json; render: render from those files; keyframes: draw the contours of "
        "the frames (default: 10 spread over the sequence) into keyframes.png; preview: from the "
        "rendered PNG frames, a movie, a contact sheet and a review page under preview/",
    )
    parser.add_argument("--out", type=_directory, help="output directory (output.directory)")
    parser.add_argument("--spp", type=_positive, help="samples per pixel (render.spp)")
    parser.add_argument(
        "--noise",
        type=_noise,
        help="adaptive sampling: each pixel's target relative noise, e.g. 0.02; render.spp is "
        "then the most a pixel takes (render.noise)",
    )
    parser.add_argument(
        "--resolution", type=_resolution, metavar="WxH", help="image size (render.resolution)"
    )
    parser.add_argument(
        "--variant",
        choices=VARIANTS,
        help="Mitsuba variant (render.variant); auto = llvm_ad_rgb when a libLLVM 17+ is "
        "found, else scalar_rgb",
    )
    parser.add_argument("--seed", type=_seed, help="random seed of the simulation (seed)")
    _add_set(parser)
    parser.add_argument(
        "--draft",
        action="store_true",
        help="a quick look: a quarter of the resolution, 8 samples a pixel, denoised when the "
        "denoiser is installed, into draft/ of the output folder",
    )
    parser.add_argument(
        "--overwrite",
        action="store_true",
        help="render every requested frame, also those the output folder's manifest has whole "
        "for this scene (by default they are skipped)",
    )
    parser.add_argument(
        "--progress",
        choices=PROGRESS_FORMATS,
        default="frames",
        help="the progress line after each frame's FRAME line when not on a terminal: frames "
        "(default: none more), openjd (openjd_progress: 25.0, for Deadline and other Open Job "
        "Description runtimes) or tractor (TR_PROGRESS 25%%)",
    )
    engine = parser.add_mutually_exclusive_group()
    engine.add_argument(
        "--workers",
        type=_workers,
        help="render the frames on a Dask cluster of this many worker processes started on this "
        "machine, at most its cores (the simulation stays in this process)",
    )
    engine.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        type=_address,
        help="render the frames on a running Dask cluster: tcp://HOST:PORT or its scheduler "
        "file; its workers must see the output folder and the scene's files",
    )
    parser.add_argument("--debug", action="store_true", help="show the traceback of a failure")
    parser.add_argument("--version", action="version", version=f"bubble-render {__version__}")
    return parser


def build_validate_parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog="bubble-render validate",
        description="Check a scene file and print it resolved: its extends laid out, the "
        "overrides applied, every default filled in (YAML).",
    )
    parser.add_argument("scene", type=Path, help="scene file (YAML, version 1)")
    _add_set(parser)
    parser.add_argument("--debug", action="store_true", help="show the traceback of a failure")
    return parser


def _add_set(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="override any scene key by its dotted name, e.g. --set simulation.eta=0.1 "
        "(the value is read as YAML; repeatable)",
    )


def _validate(args: argparse.Namespace) -> int:
    from ruamel.yaml import YAML

    from bubble_render.scene_file import load_scene, with_overrides

    overrides = {}
    for assignment in args.set:
        overrides.update(_assignment(assignment))
    scene = with_overrides(load_scene(args.scene), overrides, where="command line")
    from bubble_render.preflight import check_machine

    check_machine(scene)
    resolved = scene.model_dump(mode="json", exclude={"source"})
    writer = YAML(typ="safe")
    writer.default_flow_style = None
    text = io.StringIO()
    writer.dump(resolved, text)
    Console().say(text.getvalue().rstrip("\n"))
    return 0


class Console:
    """Lines on stdout. One that is closed, or a pipe whose reader has gone (``| head``), only
    silences them: the frames are the product, and they go on being written."""

    def __init__(self):
        self.open = sys.stdout is not None

    def say(self, line: str) -> None:
        if not self.open:
            return
        try:
            print(line, flush=True)
        except (OSError, ValueError):  # BrokenPipeError, or a closed file
            self.open = False
            # and Python's own flush at exit must not fail on it either
            sink = os.open(os.devnull, os.O_WRONLY)
            os.dup2(sink, sys.stdout.fileno())
            os.close(sink)

    def isatty(self) -> bool:
        return self.open and sys.stdout.isatty()


class Reporter:
    """Progress: a rich bar on a terminal, plain flushed lines otherwise."""

    def __init__(self, total: int, console: Console, progress: str = "frames"):
        self.total = total
        self.done = 0
        self.console = console
        self.progress = PROGRESS_FORMATS[progress]
        self.skipped = 0
        self._progress = None
        if console.isatty():
            from rich.progress import BarColumn, Progress, TextColumn, TimeRemainingColumn

            self._progress = Progress(
                TextColumn("[bold]frames"),
                BarColumn(),
                TextColumn("{task.completed}/{task.total}"),
                TimeRemainingColumn(),
                TextColumn("{task.description}"),
            )
            self._task = self._progress.add_task("", total=total)
            self._progress.start()

    def frame(self, done) -> None:
        self.done += 1
        self.skipped += done.skipped
        first = done.paths[0] if done.paths else ""
        if self._progress is not None:
            self._progress.update(self._task, advance=1, description=f"frame {done.frame}")
        else:
            if done.skipped:
                self.console.say(f"FRAME {done.frame} SKIPPED (up to date) {first}")
            else:
                self.console.say(f"FRAME {done.frame} DONE {done.seconds:.2f}s {first}")
            if self.progress is not None:
                self.console.say(self.progress.format(percent=100.0 * self.done / self.total))

    def close(self) -> None:
        if self._progress is not None:
            self._progress.stop()


def _overrides(args: argparse.Namespace) -> dict[str, object]:
    pairs = {
        "output.directory": str(args.out) if args.out else None,
        "render.spp": args.spp,
        "render.noise": args.noise,
        "render.resolution": args.resolution,
        "render.variant": args.variant,
        "seed": args.seed,
    }
    flags = {key: value for key, value in pairs.items() if value is not None}
    for assignment in args.set:
        flags.update(_assignment(assignment))
    return flags


def _assignment(text: str) -> dict[str, object]:
    """A ``--set KEY=VALUE`` as ``{key: value}``, the value read as YAML."""
    key, sep, value = text.partition("=")
    if not sep or not key:
        raise SceneError(f"--set {text[:60]!r} is not KEY=VALUE", source="command line")
    from bubble_render.scene_file import parse_value

    return {key.strip(): parse_value(value)}  # null included: the key's own check decides


def _frames(args: argparse.Namespace, scene, default: list[int]) -> list[int]:
    """The frames asked for with ``--frames`` (checked against the sequence before they are
    expanded), or `default`."""
    if args.frames is None:
        return default
    from bubble_render.pipeline import check_frames

    try:
        return check_frames(scene, parse_frame_range(args.frames, scene.frames.count))
    except ValueError as error:
        raise SceneError(str(error), source="command line", key="--frames") from None
    except SceneError as error:  # the pipeline's words for Python, ours for the command line
        raise SceneError(error.message, source="command line", key="--frames") from None


@contextmanager
def _stoppable() -> Iterator[list[int]]:
    """SIGINT, SIGTERM and SIGHUP ask the run to stop: the list it gives holds the signal that came,
    and the run stops at its next check (`_check_stop`: between frames). A handler that raised
    at once would raise inside whatever runs, a C++ extension's start-up included, which aborts
    the process. A second signal stops at once."""
    came: list[int] = []

    def stop(signum, _frame):
        if came:
            print(
                f"stopped by a second {signal.Signals(signum).name}: a frame being written may "
                "leave its temporary file",
                file=sys.stderr,
                flush=True,
            )
            os._exit(128 + signum)
        came.append(signum)
        stopping.ask(signum)  # for long work before the first frame, which checks it

    if threading.current_thread() is not threading.main_thread():
        yield came
        return
    previous = {signum: signal.signal(signum, stop) for signum in STOP_SIGNALS}
    try:
        yield came
    finally:
        for signum, handler in previous.items():
            signal.signal(signum, handler)
        stopping.clear()


def _check_stop(came: list[int]) -> None:
    """Stop here if a signal came."""
    if came:
        raise stopping.StopRequested(came[0])


#: the longest error line printed: what a hostile value quoted in it may grow to
MESSAGE_LIMIT = 400


def _stopped(signum: int) -> int:
    name = signal.Signals(signum).name
    # a hung-up terminal takes no more lines: the exit code still says it
    with contextlib.suppress(OSError):
        print(f"stopped by {name}: the frames written so far are complete", file=sys.stderr)
    return 128 + signum


def run(argv: list[str] | None = None) -> int:
    debug = False
    try:
        # first of all: a signal from here on gives one line (this module imports only the
        # standard library, so the moments before are few)
        with _stoppable() as came:
            argv = sys.argv[1:] if argv is None else list(argv)
            validating = argv[:1] == ["validate"]
            parser = build_validate_parser() if validating else build_parser()
            args = parser.parse_args(argv[1:] if validating else argv)
            debug = args.debug
            try:
                return _validate(args) if validating else _run(args, came)
            except Exception:
                if came:  # a failure once a stop was asked for: the stop is the news
                    raise stopping.StopRequested(came[0]) from None
                raise
    except stopping.StopRequested as stop:
        return _stopped(stop.signum)
    except KeyboardInterrupt:  # in the few moments before the handler is in place
        return _stopped(signal.SIGINT)
    except SceneError as error:
        print(shortened(str(error), MESSAGE_LIMIT), file=sys.stderr)
        if debug:
            traceback.print_exc()
        return 2
    except Exception as error:
        kind = "error" if isinstance(error, BubbleRenderError) else type(error).__name__
        print(shortened(f"{kind}: {error}", MESSAGE_LIMIT), file=sys.stderr)
        if debug:
            traceback.print_exc()
        return 1


def _run(args: argparse.Namespace, came: list[int]) -> int:
    from bubble_render.scene_file import load_scene, with_overrides

    console = Console()
    scene = with_overrides(load_scene(args.scene), _overrides(args), where="command line")
    from bubble_render import budget, pipeline
    from bubble_render.stages import STAGES

    if args.draft:
        scene = pipeline.draft_scene(scene)

    default = STAGES[args.stage].default_frames(scene)
    # every check before Mitsuba is loaded: a refusal is quick and small
    prepared = pipeline.prepare(scene, _frames(args, scene, default), args.stage)
    frames = prepared.frames
    _check_stop(came)
    variant = ""
    if prepared.stage.renders:
        from bubble_render.render.variant import choose_variant

        choice = choose_variant(scene.render.variant)
        if choice.warning:
            print(choice.warning, file=sys.stderr, flush=True)
        variant = choice.variant
        for warning in (
            budget.adaptive_sampling_warning(scene, variant),
            budget.slow_geometry_warning(scene),
        ):
            if warning:
                print(warning, file=sys.stderr, flush=True)
    engine = None
    if args.workers or args.scheduler:  # its own checks, before the run is announced
        from bubble_render.cluster import cluster_frames

        engine = cluster_frames(
            prepared, variant, args.overwrite, workers=args.workers, scheduler=args.scheduler
        )
    width, height = scene.render.resolution
    what = args.stage
    if variant:
        memory = budget.size_text(budget.estimate(scene, len(frames)).bytes)
        what = f"{width}x{height} at {scene.render.spp} spp, {variant}, about {memory} of memory"
    console.say(
        f"bubble-render {__version__}: {args.scene}, {len(frames)} frame(s), {what}"
        f" -> {scene.output.directory}"
    )
    start = time.perf_counter()
    one_file = prepared.stage.whole_run
    reporter = Reporter(1 if one_file else len(frames), console, args.progress)
    finished = engine if engine is not None else prepared.run(variant, args.overwrite)
    try:
        for done in finished:
            reporter.frame(done)
            _check_stop(came)
        _check_stop(came)
    finally:
        finished.close()  # a stop waits here for the frame being written
        reporter.close()
    elapsed = time.perf_counter() - start
    skipped = f", {reporter.skipped} skipped (up to date)" if reporter.skipped else ""
    console.say(
        f"done: {len(frames)} frame(s) in {elapsed:.1f}s ({elapsed / len(frames):.2f}s per frame)"
        f"{skipped}"
    )
    return 0


def main() -> None:
    sys.exit(run())


if __name__ == "__main__":
    main()
