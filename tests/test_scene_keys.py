"""README's table of scene file keys stays in step with the scene models: a row for every key."""

from __future__ import annotations

import re
import runpy
from pathlib import Path

import pytest
from pydantic import BaseModel, Field, create_model

from bubble_render.scene import Bubbles, Frames, Scene, Source

ROOT = Path(__file__).resolve().parents[1]
MAKER = runpy.run_path(str(ROOT / "docs" / "make_scene_keys.py"))
README = (ROOT / "README.md").read_text(encoding="utf-8")


def unlisted_keys(scene_model: type[BaseModel]) -> list[str]:
    """The keys of a scene file that neither have a row of their own nor are named in the row
    of the key they lie under (``bubbles.sources``' row names ``rate``)."""
    meanings = {
        key: row.meaning for row in MAKER["scene_key_rows"](scene_model) for key in row.keys
    }
    unlisted = []

    def visit(model: type[BaseModel], prefix: str, enclosing: str | None) -> None:
        for name, field in model.model_fields.items():
            if field.exclude:
                continue
            key = prefix + name
            if key in meanings:
                meaning = meanings[key]
            elif enclosing is not None and re.search(rf"\b{name}\b", enclosing):
                meaning = enclosing
            elif enclosing is None and MAKER["is_model"](field.annotation):
                meaning = None  # a heading: its fields have rows of their own
            else:
                unlisted.append(key)
                continue
            for inner in MAKER["models_in"](field.annotation):
                visit(inner, f"{key}.", meaning)

    visit(scene_model, "", None)
    return unlisted


def table_rows(text: str) -> set[str]:
    return {line for line in text.splitlines() if line.startswith("| `")}


def test_the_readme_table_is_generated_from_the_scene_models():
    assert MAKER["readme_with_table"](README, MAKER["scene_key_table"]()) == README, (
        "README.md's table of scene keys is out of date: run .venv/bin/python "
        "docs/make_scene_keys.py"
    )


def test_every_key_of_a_scene_file_has_a_row_or_is_named_in_its_row():
    assert unlisted_keys(Scene) == []
    rows = MAKER["scene_key_rows"]()
    keys = [key for row in rows for key in row.keys]
    assert len(keys) == len(set(keys))
    assert keys[:2] == ["version", "extends"]
    assert ("output.display", "output.view") in [row.keys for row in rows]
    assert "source" not in keys


def test_a_key_nested_in_a_row_must_be_named_there():
    jittered = create_model("JitteredSource", __base__=Source, jitter=(float, 0.0))
    sources_field = Bubbles.model_fields["sources"]
    grown_bubbles = create_model(
        "GrownBubbles",
        __base__=Bubbles,
        sources=(
            list[jittered],
            Field(default_factory=list, description=sources_field.description),
        ),
    )
    grown = create_model("GrownScene", __base__=Scene, bubbles=(grown_bubbles, ...))
    assert unlisted_keys(grown) == ["bubbles.sources.jitter"]


def test_a_changed_description_leaves_the_readme_out_of_date():
    reworded = create_model(
        "RewordedScene", __base__=Scene, seed=(int, Field(0, description="the one seed"))
    )
    reworded_table = MAKER["scene_key_table"](reworded)
    assert MAKER["readme_with_table"](README, reworded_table) != README
    table = MAKER["scene_key_table"]()
    old_row = next(row for row in table_rows(table) if row.startswith("| `seed` |"))
    assert table_rows(table) ^ table_rows(reworded_table) == {
        old_row,
        "| `seed` | `0` | the one seed |",
    }


def test_a_row_takes_its_default_from_the_model():
    longer = create_model(
        "LongerFrames", __base__=Frames, count=(int, Field(96, description="frames"))
    )
    scene = create_model("LongerScene", __base__=Scene, frames=(longer, longer()))
    rows = {row.keys: row for row in MAKER["scene_key_rows"](scene)}
    assert rows[("frames.count",)].default == "`96`"
    assert rows[("render.background_distance",)].default == "`6` (paper), `0.5` (realistic)"
    assert rows[("render.camera.focus_distance",)].default == "(the target's)"


def test_a_field_without_a_description_is_refused():
    foggy = create_model("FoggyScene", __base__=Scene, fog=(float, 0.0))
    with pytest.raises(ValueError, match="fog has no description"):
        MAKER["scene_key_table"](foggy)


def test_a_readme_without_the_markers_is_refused():
    with pytest.raises(ValueError, match="scene-keys"):
        MAKER["readme_with_table"](README.replace(MAKER["END"], ""), MAKER["scene_key_table"]())
