"""The package's annotations hold: mypy, configured in pyproject.toml, finds no error in it."""

from pathlib import Path

import pytest
from mypy import api

ROOT = Path(__file__).resolve().parents[1]
CONFIG = ["--config-file", str(ROOT / "pyproject.toml"), "--cache-dir", str(ROOT / ".mypy_cache")]


@pytest.fixture
def package_path(tmp_path, monkeypatch):
    """A folder holding the package under its import name: the repository root is the package,
    and mypy finds a package by its folder's name."""
    (tmp_path / "bubble_render").symlink_to(ROOT, target_is_directory=True)
    monkeypatch.setenv("MYPYPATH", str(tmp_path))
    return tmp_path


def test_the_package_type_checks(package_path):
    report, errors, status = api.run([*CONFIG, "-p", "bubble_render"])
    assert status == 0, report + errors
    # every module of the package was checked, none left out by the configuration
    modules = len([*ROOT.glob("*.py"), *ROOT.glob("sim/*.py"), *ROOT.glob("render/*.py")])
    assert f"in {modules} source files" in report


def test_the_configuration_reports_a_wrong_annotation(tmp_path):
    wrong = tmp_path / "wrong.py"
    wrong.write_text('def count() -> int:\n    return "three"\n')
    report, _, status = api.run([*CONFIG, str(wrong)])
    assert status == 1
    assert "[return-value]" in report
