"""Render the gallery of shipped scenes: one frame of each, at 320x180, into docs/gallery/.

Run by hand from the repository root after a scene changes:
``.venv/bin/python docs/make_gallery.py [NAME ...]`` (a minute or two on 2 cores); it writes
`docs/gallery.md` too, which lists the scenes and their pictures; `tests/test_gallery.py` fails
when a shipped scene has no entry or no picture.
"""

from __future__ import annotations

import re
import shutil
import sys
import tempfile
from pathlib import Path

from bubble_render.pipeline import run
from bubble_render.render.variant import choose_variant
from bubble_render.scene_file import load_scene, with_overrides

ROOT = Path(__file__).resolve().parents[1]
#: the frame shown of a scene: two thirds of the way through, where most has happened
SHARE = 2 / 3


def picture_name(scene_path: Path) -> str:
    """The gallery picture of a scene file: its path under scenes/, slashes as dashes."""
    return scene_path.relative_to(ROOT / "scenes").with_suffix("").as_posix().replace("/", "-")


def gallery_page() -> str:
    """docs/gallery.md: every shipped scene, what its file's first comment says, its command
    and its picture."""
    lines = [
        "# Gallery",
        "",
        "One frame of every scene under `scenes/` (two thirds of the way through, at 320 px "
        "across), made by `docs/make_gallery.py`; `tests/test_gallery.py` checks that every "
        "scene has its picture and that this page lists them all.",
    ]
    for path in sorted((ROOT / "scenes").rglob("*.yaml")):
        name, relative = picture_name(path), path.relative_to(ROOT).as_posix()
        comment = []
        for line in path.read_text().splitlines():
            if not line.startswith("#"):
                break
            comment.append(line.lstrip("# ").strip())
        # the comment's first sentence (a "Fig. 5" inside it does not end it)
        summary = re.split(r"\.(?=\s+\D|$)", " ".join(comment))[0] + "."
        lines += [
            "",
            f"## {relative}",
            "",
            summary,
            "",
            f"`.venv/bin/bubble-render {relative}`",
            "",
            f"![{name}](gallery/{name}.png)",
        ]
    return "\n".join(lines) + "\n"


def main() -> None:
    variant = choose_variant("auto").variant
    wanted = sys.argv[1:]
    for path in sorted((ROOT / "scenes").rglob("*.yaml")):
        name = picture_name(path)
        if wanted and name not in wanted:
            continue
        with tempfile.TemporaryDirectory() as folder:
            scene = load_scene(path)
            width, height = scene.render.resolution
            scene = with_overrides(
                scene,
                {
                    "output.directory": folder,
                    "output.formats": ["png"],
                    "output.meshes": False,
                    "output.usd": False,
                    "render.resolution": [320, round(320 * height / width)],
                },
            )
            frame = max(1, round(scene.frames.count * SHARE))
            done = list(run(scene, [frame], "all", variant))[-1]
            shutil.copyfile(done.paths[0], ROOT / "docs" / "gallery" / f"{name}.png")
            print(f"{name}: frame {frame}")
    (ROOT / "docs" / "gallery.md").write_text(gallery_page())


if __name__ == "__main__":
    main()
