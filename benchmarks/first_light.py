"""Figures of "First light": the README's two commands, timed from a fresh clone.

Run by hand from the repository root: ``python3 benchmarks/first_light.py``. It clones the
committed HEAD into a temporary folder, runs the README's first command (set-up, then the default
render) and its second (set-up, lint, tests), and prints their wall times and the seconds per
frame the render reported. The set-up's system packages (apt) are already installed on a machine
that ran it once, so the set-up time measured is the virtual environment and the package.
"""

from __future__ import annotations

import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def readme_commands() -> list[str]:
    text = (ROOT / "README.md").read_text()
    block = re.search(r"```[a-z]*\n(.*?)```", text, re.S)
    return [line for line in block[1].splitlines() if line.strip()]


def timed(command: str, cwd: Path) -> tuple[float, str]:
    start = time.perf_counter()
    result = subprocess.run(
        command, shell=True, cwd=cwd, capture_output=True, text=True, check=False
    )
    elapsed = time.perf_counter() - start
    if result.returncode != 0:
        sys.exit(f"{command!r} failed ({result.returncode}):\n{result.stdout}\n{result.stderr}")
    return elapsed, result.stdout


def main() -> None:
    render_command, test_command = readme_commands()
    with tempfile.TemporaryDirectory() as folder:
        clone = Path(folder) / "bubble-render"
        subprocess.run(["git", "clone", "-q", str(ROOT), str(clone)], check=True)
        first_seconds, output = timed(render_command, clone)
        per_frame = re.search(r"\(([\d.]+)s per frame\)", output)[1]
        test_seconds, test_output = timed(test_command, clone)
        summary = test_output.strip().splitlines()[-1]
    print(f"README command 1 (fresh clone, set-up + render): {first_seconds:.1f} s")
    print(f"default scene, seconds per frame:                 {per_frame} s")
    print(f"README command 2 (set-up check + lint + tests):   {test_seconds:.1f} s  [{summary}]")


if __name__ == "__main__":
    main()
