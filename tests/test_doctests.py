"""Every example in the package's docstrings runs and holds.

The modules are found by walking the package, so an example added anywhere runs here without
a test of its own; the known set guards against the walk quietly finding none.
"""

from __future__ import annotations

import doctest
import importlib
import pkgutil

import pytest

import bubble_render


def _modules_with_examples() -> dict[str, list[doctest.DocTest]]:
    """Each module of the package whose docstrings hold examples: its doctests."""
    finder = doctest.DocTestFinder()
    found = {}
    for module_info in pkgutil.walk_packages(bubble_render.__path__, prefix="bubble_render."):
        module = importlib.import_module(module_info.name)
        tests = [test for test in finder.find(module) if test.examples]
        if tests:
            found[module_info.name] = tests
    return found


EXAMPLES = _modules_with_examples()


def test_the_walk_finds_the_modules_known_to_hold_examples():
    known = {
        "bubble_render.budget",
        "bubble_render.frames",
        "bubble_render.render.footprint",
        "bubble_render.render.plate",
        "bubble_render.render.samples",
        "bubble_render.render.shutter",
        "bubble_render.sim.contour",
        "bubble_render.sim.physics",
    }
    assert known <= set(EXAMPLES)


@pytest.mark.parametrize("name", sorted(EXAMPLES))
def test_the_examples_hold(name):
    runner = doctest.DocTestRunner(optionflags=doctest.ELLIPSIS)
    for test in EXAMPLES[name]:
        runner.run(test)
    results = runner.summarize(verbose=False)
    assert results.attempted > 0 and results.failed == 0
