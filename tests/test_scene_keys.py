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


#: a Markdown code span: what the README writes between backticks
CODE_SPAN = re.compile(r"`([^`]+)`")


def names_as_code(meaning: str, name: str) -> bool:
    """Whether a row's `meaning` names the key `name` as code: a code span of its own
    (`` `rate` ``), or a key of a backticked ``{...}`` list (`` `{count, radius: [min, max]}` ``).
    The word in plain prose, or as a value in a list (`` `{distribution: uniform}` `` names no
    key ``uniform``), does not count."""
    listed = re.compile(rf"[{{,]\s*{re.escape(name)}\s*[:,}}]")
    return any(
        span == name or (span.startswith("{") and listed.search(span))
        for span in CODE_SPAN.findall(meaning)
    )


def unlisted_keys(scene_model: type[BaseModel]) -> list[str]:
    """The keys of a scene file that neither have a row of their own nor are named as code in
    the row of the key they lie under (``bubbles.sources``' row names `` `rate` ``)."""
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
            elif enclosing is not None and names_as_code(enclosing, name):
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


def _scene_with_a_source_field(name: str) -> type[Scene]:
    """The scene model with one more field, `name`, on each of ``bubbles.sources``, whose row
    in README stays as it is."""
    grown_source = create_model("GrownSource", __base__=Source, **{name: (float, 0.0)})
    sources_field = Bubbles.model_fields["sources"]
    grown_bubbles = create_model(
        "GrownBubbles",
        __base__=Bubbles,
        sources=(
            list[grown_source],
            Field(default_factory=list, description=sources_field.description),
        ),
    )
    return create_model("GrownScene", __base__=Scene, bubbles=(grown_bubbles, ...))


def test_a_key_nested_in_a_row_must_be_named_there():
    assert unlisted_keys(_scene_with_a_source_field("jitter")) == ["bubbles.sources.jitter"]


@pytest.mark.parametrize(
    "name",
    [
        "default",  # the sources row says "(default 1)", in plain prose only
        "lognormal",  # in `{distribution: lognormal, ...}`, but as a value, not a key
    ],
)
def test_a_nested_key_named_only_in_prose_or_as_a_value_is_unlisted(name):
    meaning = next(
        row.meaning for row in MAKER["scene_key_rows"]() if row.keys == ("bubbles.sources",)
    )
    assert re.search(rf"\b{name}\b", meaning)  # the row has the word: a loose reading passes
    assert unlisted_keys(_scene_with_a_source_field(name)) == [f"bubbles.sources.{name}"]


def test_only_a_code_span_of_its_own_or_a_listed_key_names_a_key():
    assert names_as_code("each `{name, shape: point}`", "shape")
    assert names_as_code("`rate` bubbles a second", "rate")
    assert not names_as_code("released at a steady rate", "rate")
    assert not names_as_code("`rated` bubbles, `{rates: [1, 2]}`", "rate")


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
