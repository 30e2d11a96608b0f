"""An earlier commit checked out beside this one, and a program run with either's package, for
the benchmarks that compare them."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


@contextmanager
def checked_out(commit: str, folder: Path) -> Iterator[Path]:
    """`commit` as a detached worktree at `folder`, removed on leaving."""
    added = subprocess.run(
        ["git", "-C", str(ROOT), "worktree", "add", "--detach", str(folder), commit],
        capture_output=True,
        text=True,
    )
    if added.returncode:
        raise SystemExit(f"no worktree of {commit}:\n{added.stderr}")
    try:
        yield folder
    finally:
        subprocess.run(
            ["git", "-C", str(ROOT), "worktree", "remove", "--force", str(folder)], check=True
        )


def run_with_package(package_root: Path, program: str, *arguments: str):
    """The JSON the last line of `program`'s output holds, run with ``python -c`` and
    `arguments` where ``import bubble_render`` finds the package at `package_root`."""
    with tempfile.TemporaryDirectory() as parent:
        (Path(parent) / "bubble_render").symlink_to(package_root)
        # run from `parent`: the repository root on the path would put its modules (scene.py,
        # render/) beside the package's
        paths = (parent, os.environ.get("PYTHONPATH", ""))
        done = subprocess.run(
            [sys.executable, "-c", program, *arguments],
            env={**os.environ, "PYTHONPATH": os.pathsep.join(filter(None, paths))},
            cwd=parent,
            capture_output=True,
            text=True,
        )
    if done.returncode:
        raise SystemExit(f"measuring {package_root} failed:\n{done.stderr}")
    return json.loads(done.stdout.strip().splitlines()[-1])
