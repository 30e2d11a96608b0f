"""``bubble-render SCENE.yaml``: the only place that parses arguments and prints.

Exit codes: 0 when every requested frame was written, 2 for bad input (scene file or flags),
1 for any other failure. Progress is a bar on a terminal and one flushed line per frame
otherwise (``FRAME 12 DONE 1.84s renders/bubbles.0012.exr``), which render farms can match.
"""

from __future__ import annotations

import argparse
import sys
import time
import traceback
from pathlib import Path

from bubble_render import __version__
from bubble_render.errors import BubbleRenderError, SceneError
from bubble_render.frames import parse_frame_range
from bubble_render.scene import VARIANTS, load_scene, parse_value, with_overrides


def _frame_range(text: str) -> list[int]:
    try:
        return parse_frame_range(text)
    except ValueError as error:
        raise argparse.ArgumentTypeError(str(error)) from None


def _resolution(text: str) -> tuple[int, int]:
    width, sep, height = text.lower().partition("x")
    if not sep or not width.isdigit() or not height.isdigit():
        raise argparse.ArgumentTypeError(f"{text!r} is not WIDTHxHEIGHT, e.g. 640x360")
    return int(width), int(height)


def _positive(text: str) -> int:
    if not text.isdigit() or int(text) < 1:
        raise argparse.ArgumentTypeError(f"{text!r} is not a positive whole number")
    return int(text)


def _seed(text: str) -> int:
    if not text.isdigit():
        raise argparse.ArgumentTypeError(f"{text!r} is not a whole number >= 0")
    return int(text)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="bubble-render",
        description="Simulate rising, coalescing air bubbles (NDgBCA) and render them over an "
        "underwater plate into EXR/PNG frame sequences.",
    )
    parser.add_argument("scene", type=Path, help="scene file (YAML, version 1)")
    parser.add_argument(
        "--frames",
        type=_frame_range,
        help="frames to render: 1-48, 1-48x2 (every 2nd), 5,7,9 or a mix (default: all)",
    )
    parser.add_argument(
        "--stage",
        choices=("all", "sim", "render", "keyframes"),
        default="all",
        help="all (default): simulate and render; sim: simulate only, writing "
        "sim/frame.####.json; render: render from those files; keyframes: draw the contours of "
        "the frames (default: 10 spread over the sequence) into keyframes.png",
    )
    parser.add_argument("--out", type=Path, help="output directory (output.directory)")
    parser.add_argument("--spp", type=_positive, help="samples per pixel (render.spp)")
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
    parser.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="override any scene key by its dotted name, e.g. --set simulation.eta=0.1 "
        "(the value is read as YAML; repeatable)",
    )
    parser.add_argument("--debug", action="store_true", help="show the traceback of a failure")
    parser.add_argument("--version", action="version", version=f"bubble-render {__version__}")
    return parser


class Reporter:
    """Progress: a rich bar on a terminal, plain flushed lines otherwise."""

    def __init__(self, total: int):
        self.total = total
        self.done = 0
        self._progress = None
        if sys.stdout.isatty():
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
        first = done.paths[0] if done.paths else ""
        if self._progress is not None:
            self._progress.update(self._task, advance=1, description=f"frame {done.frame}")
        else:
            print(f"FRAME {done.frame} DONE {done.seconds:.2f}s {first}", flush=True)

    def close(self) -> None:
        if self._progress is not None:
            self._progress.stop()


def _overrides(args: argparse.Namespace) -> dict[str, object]:
    pairs = {
        "output.directory": str(args.out) if args.out else None,
        "render.spp": args.spp,
        "render.resolution": args.resolution,
        "render.variant": args.variant,
        "seed": args.seed,
    }
    for assignment in args.set:
        key, sep, value = assignment.partition("=")
        if not sep or not key:
            raise SceneError(f"--set {assignment!r} is not KEY=VALUE", source="command line")
        pairs[key.strip()] = parse_value(value)
    return {key: value for key, value in pairs.items() if value is not None}


def run(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        scene = with_overrides(load_scene(args.scene), _overrides(args))
        from bubble_render import pipeline

        default = (
            pipeline.keyframe_frames(scene)
            if args.stage == "keyframes"
            else list(range(1, scene.frames.count + 1))
        )
        frames = pipeline.check_frames(scene, args.frames or default)
        variant = ""
        if args.stage in ("all", "render"):
            from bubble_render.render.variant import choose_variant

            choice = choose_variant(scene.render.variant)
            if choice.warning:
                print(choice.warning, file=sys.stderr, flush=True)
            variant = choice.variant
        width, height = scene.render.resolution
        what = f"{width}x{height} at {scene.render.spp} spp, {variant}" if variant else args.stage
        print(
            f"bubble-render {__version__}: {args.scene}, {len(frames)} frame(s), {what}"
            f" -> {scene.output.directory}",
            flush=True,
        )
        start = time.perf_counter()
        reporter = Reporter(1 if args.stage == "keyframes" else len(frames))
        try:
            for done in pipeline.run(scene, frames, args.stage, variant):
                reporter.frame(done)
        finally:
            reporter.close()
        elapsed = time.perf_counter() - start
        print(
            f"done: {len(frames)} frame(s) in {elapsed:.1f}s "
            f"({elapsed / len(frames):.2f}s per frame)",
            flush=True,
        )
        return 0
    except SceneError as error:
        print(f"{error}", file=sys.stderr)
        if args.debug:
            traceback.print_exc()
        return 2
    except KeyboardInterrupt:
        print("interrupted: the frames written so far are complete", file=sys.stderr)
        return 130
    except Exception as error:
        kind = "error" if isinstance(error, BubbleRenderError) else type(error).__name__
        print(f"{kind}: {error}", file=sys.stderr)
        if args.debug:
            traceback.print_exc()
        return 1


def main() -> None:
    sys.exit(run())


if __name__ == "__main__":
    main()
