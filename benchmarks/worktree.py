"""An earlier commit checked out beside this one, for the benchmarks that run it."""

from __future__ import annotations

import subprocess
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
