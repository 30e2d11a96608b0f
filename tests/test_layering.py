"""Scene layering (``extends:``) and ``bubble-render validate``: a look swap is a few lines."""

from __future__ import annotations

from pathlib import Path

import pytest

from bubble_render.cli import run
from bubble_render.errors import SceneError
from bubble_render.scene_file import load_scene, parse_scene, with_overrides

SCENES = Path(__file__).resolve().parents[1] / "scenes"


def _dump(scene) -> dict:
    return scene.model_dump(mode="json", exclude={"source"})


def test_a_swap_scene_is_the_default_with_its_own_keys_laid_over():
    swap = load_scene(SCENES / "swap-dusk-reef.yaml")
    expected = with_overrides(
        load_scene(SCENES / "default.yaml"),
        {
            "render.spp": 64,
            "render.background": "plates/dusk-reef.exr",
            "render.environment": {"image": "environments/torch.exr"},
            "render.exposure": 0.5,
            "render.water": {"absorption": True, "metres_per_unit": 0.1},
            "output.directory": "renders/swap-dusk-reef",
        },
    )
    assert _dump(swap) == _dump(expected)
    assert len((SCENES / "swap-dusk-reef.yaml").read_text().split("extends:")[1].splitlines()) < 12


def test_mappings_merge_and_lists_replace(tmp_path):
    base = tmp_path / "base.yaml"
    base.write_text(
        "version: 1\nbubbles: {placed: [{center: [0, 0], radius: 0.5}, "
        "{center: [2, 0], radius: 0.4}]}\nrender: {spp: 8, max_depth: 6}\n"
    )
    child = tmp_path / "child.yaml"
    child.write_text(
        "extends: base.yaml\nbubbles: {placed: [{center: [1, 0], radius: 0.3}]}\n"
        "render: {spp: 16}\n"
    )
    scene = load_scene(child)
    assert (scene.render.spp, scene.render.max_depth) == (16, 6)  # merged key by key
    assert [bubble.center for bubble in scene.bubbles.placed] == [(1.0, 0.0)]  # replaced


def test_the_bases_own_images_are_found_from_its_folder(tmp_path):
    child = tmp_path / "elsewhere" / "look.yaml"
    child.parent.mkdir()
    child.write_text(f"extends: {SCENES / 'swap-dusk-reef.yaml'}\nrender: {{spp: 4}}\n")
    scene = load_scene(child)
    assert scene.resolve_input(scene.render.background).resolve() == (
        SCENES / "plates" / "dusk-reef.exr"
    )


def test_a_loop_of_extends_is_refused(tmp_path):
    (tmp_path / "a.yaml").write_text("extends: b.yaml\nseed: 1\n")
    (tmp_path / "b.yaml").write_text("extends: a.yaml\nseed: 2\n")
    with pytest.raises(SceneError, match="extends itself") as refusal:
        load_scene(tmp_path / "a.yaml")
    assert refusal.value.key == "extends"


def test_a_problem_in_the_base_names_the_base_and_one_in_the_layer_its_line(tmp_path):
    (tmp_path / "base.yaml").write_text("version: 1\nbubbles: {placed: []}\nrender: {spp: -3}\n")
    (tmp_path / "child.yaml").write_text("extends: base.yaml\n")
    with pytest.raises(SceneError) as refusal:
        load_scene(tmp_path / "child.yaml")
    assert refusal.value.source.endswith("base.yaml") and refusal.value.key == "render.spp"
    (tmp_path / "base.yaml").write_text("version: 1\nbubbles: {placed: []}\n")
    (tmp_path / "child.yaml").write_text("extends: base.yaml\nrender:\n  spq: 3\n")
    with pytest.raises(SceneError, match="unknown key") as refusal:
        load_scene(tmp_path / "child.yaml")
    assert refusal.value.source.endswith("child.yaml") and refusal.value.line == 3


def test_validate_prints_the_resolved_scene_which_reads_back_the_same(capsys):
    path = SCENES / "swap-murky-lake.yaml"
    assert run(["validate", str(path), "--set", "render.spp=12"]) == 0
    printed = capsys.readouterr().out
    assert "extends" not in printed
    again = parse_scene(printed, source=path)
    assert _dump(again) == _dump(with_overrides(load_scene(path), {"render.spp": 12}))


def test_validate_refuses_a_bad_scene_in_one_line(tmp_path, capsys):
    bad = tmp_path / "bad.yaml"
    bad.write_text("extends: nowhere.yaml\n")
    assert run(["validate", str(bad)]) == 2
    assert len(capsys.readouterr().err.strip().splitlines()) == 1
