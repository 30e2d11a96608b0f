"""The Python API through its public face: the docs page's example runs as written."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import bubble_render

ROOT = Path(__file__).resolve().parents[1]


def test_the_api_names_are_all_there_and_load_lazily():
    assert all(callable(getattr(bubble_render, name)) for name in bubble_render.__all__[1:])
    # importing the package loads none of the stages (a refused command line stays quick)
    code = "import sys, bubble_render; print([m for m in sys.modules if 'bubble_render.' in m])"
    loaded = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert loaded.stdout.strip() == "[]"


def test_the_docs_example_runs(tmp_path, monkeypatch, capsys):
    page = (ROOT / "docs" / "api.md").read_text()
    example = re.search(r"```python\n(.*?)```", page, re.DOTALL)[1]
    assert len(example.strip().splitlines()) <= 11  # the page promises a short one
    (tmp_path / "scenes").symlink_to(ROOT / "scenes")
    monkeypatch.chdir(tmp_path)
    exec(compile(example, "docs/api.md", "exec"), {})
    printed = capsys.readouterr().out.splitlines()
    assert printed[0] == "1 7 bubbles" and len(printed) == 48 + 1 + 2
    assert printed[-1] == "frame 24 -> renders/default/bubbles.0024.exr"
    assert (tmp_path / "renders" / "default" / "bubbles.0024.exr").exists()
