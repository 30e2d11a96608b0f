"""The job templates under farm/: valid for their farm, and their commands render the frames of a
one-process run, step by step and chunk by chunk as the farm would run them."""

from __future__ import annotations

import re
import shlex
import xml.etree.ElementTree as ElementTree
from pathlib import Path

import pytest
from manifests import checksums
from ruamel.yaml import YAML

from bubble_render.cli import run
from bubble_render.frames import parse_frame_range

FARM = Path(__file__).resolve().parents[1] / "farm"

SCENE = """\
version: 1
seed: 4
frames: {count: 12}
bubbles:
  placed:
    - {center: [-0.7, -0.5], radius: 0.45}
    - {center: [0.6, -0.2], radius: 0.4}
render: {resolution: [32, 20], spp: 2, max_depth: 6}
output: {directory: OUT}
"""


@pytest.fixture
def reference(write_scene, tmp_path) -> dict:
    """The frames of one process rendering the whole sequence: their checksums."""
    assert run([str(write_scene(SCENE)), "--out", str(tmp_path / "one")]) == 0
    return checksums(tmp_path / "one")


def _openjd_tasks(parameters: dict[str, str]) -> list[tuple[str, list[str]]]:
    """Each task of the Open Job Description template, in step order: its step and its command
    line, as a runtime would resolve it (openjd-model)."""
    from openjd.model import (
        StepParameterSpaceIterator,
        SymbolTable,
        create_job,
        decode_job_template,
        preprocess_job_parameters,
    )

    document = YAML(typ="safe").load((FARM / "openjd-job.yaml").read_text())
    template = decode_job_template(template=document, supported_extensions=["TASK_CHUNKING"])
    values = preprocess_job_parameters(
        job_template=template,
        job_parameter_values=parameters,
        job_template_dir=FARM,
        current_working_dir=Path.cwd(),
    )
    job = create_job(job_template=template, job_parameter_values=values)
    symbols = {f"Param.{name}": value.value for name, value in values.items()}
    tasks = []
    for step in job.steps:
        action = step.script.actions.onRun
        space = step.parameterSpace
        for task in StepParameterSpaceIterator(space=space) if space else [{}]:
            table = SymbolTable(
                source={**symbols, **{f"Task.Param.{k}": v.value for k, v in task.items()}}
            )
            line = [action.command.resolve(symtab=table)]
            tasks.append((step.name, line + [arg.resolve(symtab=table) for arg in action.args]))
    return tasks


def test_the_open_job_description_template_renders_the_frames_of_one_process(
    write_scene, tmp_path, reference, capsys
):
    out = tmp_path / "farm"
    parameters = {"SceneFile": str(write_scene(SCENE)), "OutputDir": str(out)}
    tasks = _openjd_tasks({**parameters, "Frames": "1-12", "FramesPerTask": "5"})
    assert [step for step, _ in tasks] == ["Simulate", "Render", "Render", "Render"]
    capsys.readouterr()
    for _, line in tasks:
        assert line[0] == "bubble-render"  # the console script's name
        assert run(line[1:]) == 0
    progress = re.findall(r"^openjd_progress: (.+)$", capsys.readouterr().out, re.MULTILINE)
    assert all(0 <= float(value) <= 100 for value in progress) and progress[-1] == "100.0"
    assert checksums(out) == reference


def _parsed_progress(messages: list[str]) -> list[float]:
    """The progress an Open Job Description runtime reads from `messages`, its actions' output
    lines: openjd-sessions' own filter, the one its sessions put on their log."""
    import logging

    from openjd.sessions._action_filter import ActionMessageKind, ActionMonitoringFilter

    progress: list[float] = []

    def seen(kind, value, _cancel) -> None:
        if kind == ActionMessageKind.PROGRESS:
            progress.append(value)

    monitor = ActionMonitoringFilter(session_id="run", callback=seen)
    for message in messages:
        record = logging.LogRecord("openjd", logging.INFO, __file__, 0, message, None, None)
        record.session_id = "run"
        monitor.filter(record)
    return progress


def test_openjd_run_runs_the_template_end_to_end_and_its_runtime_reads_the_progress(
    write_scene, tmp_path, reference
):
    """The released command-line runtime (openjd-cli) runs the template, the Simulate step and
    then the Render step's chunks, each as a process of its own: the frames are those of one
    process, and each chunk's progress lines are read as progress, ending at 100."""
    import json
    import subprocess
    import sys

    tools = Path(sys.executable).parent
    out = tmp_path / "farm"
    parameters = {
        "SceneFile": str(write_scene(SCENE)),
        "OutputDir": str(out),
        "Frames": "1-12",
        "FramesPerTask": "5",
        "BubbleRender": str(tools / "bubble-render"),
    }
    command = [str(tools / "openjd"), "run", str(FARM / "openjd-job.yaml"), "--step", "Render"]
    command += ["--run-dependencies", "--output", "json"]
    for name, value in parameters.items():
        command += ["-p", f"{name}={value}"]
    finished = subprocess.run(command, capture_output=True, text=True, timeout=600)
    assert finished.returncode == 0, finished.stderr[-2000:]
    report = json.loads(finished.stdout)
    assert report["status"] == "success"
    assert report["chunks_run"] == 4  # Simulate, then 1-5, 6-10 and 11-12
    messages = [line["message"] for line in report["logs"] if "message" in line]
    progress = _parsed_progress(messages)
    assert all(0.0 <= value <= 100.0 for value in progress)
    assert progress.count(100.0) == 4  # each step's every process ends at 100
    assert len(progress) == 12 + 12  # a line a frame: the simulation's and the renders'
    assert checksums(out) == reference


def test_a_stepped_range_of_the_template_reaches_the_command_line(write_scene, tmp_path):
    parameters = {"SceneFile": str(write_scene(SCENE)), "OutputDir": str(tmp_path / "farm")}
    tasks = _openjd_tasks({**parameters, "Frames": "1-23:2", "FramesPerTask": "4"})
    chunks = [line[line.index("--frames") + 1] for step, line in tasks if step == "Render"]
    rendered = [frame for chunk in chunks for frame in parse_frame_range(chunk, 24)]
    assert rendered == list(range(1, 24, 2))
    assert len(chunks) == 3  # chunked as asked: a contiguous range constraint gives 12


#: the job specification's content model (OpenCue's cjsl-1.15 DTD, which released cuebots
#: serve): each element's children, in the order it allows them
CJSL_ORDER = {
    "spec": ["facility", "dept", "show", "shot", "user", "email", "uid", "job", "depends"],
    "job": ["paused", "priority", "maxretries", "maxcores", "maxgpus", "autoeat", "os", "layers"],
    "layer": ["cmd", "range", "chunk", "cores", "threadable", "memory", "timeout", "services"],
    "depend": ["depjob", "deplayer", "depframe", "onjob", "onlayer", "onframe"],
}
CJSL_REQUIRED = {"spec": {"show", "shot", "user"}, "layer": {"cmd", "range", "chunk"}}


def _in_order(element) -> bool:
    order = CJSL_ORDER[element.tag]
    names = [child.tag for child in element]
    positions = [order.index(name) for name in names]  # an unknown child raises
    return positions == sorted(positions) and CJSL_REQUIRED.get(element.tag, set()) <= set(names)


def test_the_opencue_job_follows_its_specification_and_renders_the_frames_of_one_process(
    write_scene, tmp_path, reference
):
    text = (FARM / "opencue-job.xml").read_text()
    assert "cjsl-1.15.dtd" in text.split("<spec>")[0]
    out = tmp_path / "farm"
    filled = {
        "@BUBBLE_RENDER@": "bubble-render",
        "@SCENE@": str(write_scene(SCENE)),
        "@OUTPUT@": str(out),
        "@FRAMES@": "1-12",
    }
    for placeholder, value in filled.items():
        text = text.replace(placeholder, value)
    assert "@" not in text.split("-->")[-1]  # every placeholder filled
    spec = ElementTree.fromstring(text.encode())
    for tag in CJSL_ORDER:
        assert all(_in_order(element) for element in spec.iter(tag)), tag
    layers = {layer.get("name"): layer for layer in spec.iter("layer")}
    assert all(layer.get("type") in ("Render", "Util", "Post") for layer in layers.values())
    depend = spec.find("depends/depend")
    assert depend.get("type") == "LAYER_ON_LAYER"
    assert (depend.findtext("deplayer"), depend.findtext("onlayer")) == ("render", "simulate")
    # the layers in dependency order, each frame chunk as OpenCue substitutes its tokens
    for name in ("simulate", "render"):
        layer = layers[name]
        frames = parse_frame_range(layer.findtext("range"), 12)
        for line in _opencue_commands(layer, frames):
            assert line[0] == "bubble-render"
            assert run(line[1:]) == 0
    assert checksums(out) == reference


def _opencue_commands(layer, frames: list[int]) -> list[list[str]]:
    """The layer's command for each chunk of `frames`, its #FRAMESPEC# replaced as Cuebot does
    (DispatchSupportService, FrameSet.getChunk): the chunk's frames as ranges, a stepped run
    of them written ``A-BxS``, runs joined by commas."""
    size = int(layer.findtext("chunk"))
    commands = []
    for chunk in (frames[start : start + size] for start in range(0, len(frames), size)):
        runs, start = [], 0
        while start < len(chunk):
            end = start + 1
            step = chunk[end] - chunk[start] if end < len(chunk) else 1
            while end < len(chunk) and chunk[end] - chunk[end - 1] == step:
                end += 1
            first, last = chunk[start], chunk[end - 1]
            runs.append(
                str(first)
                if first == last
                else f"{first}-{last}" + (f"x{step}" if step > 1 else "")
            )
            start = end
        commands.append(shlex.split(layer.findtext("cmd").replace("#FRAMESPEC#", ",".join(runs))))
    return commands


def test_a_stepped_range_of_the_opencue_job_keeps_its_step():
    """1-20x2 in chunks of 8: the commands name 1-15x2 and 17-19x2, the ten frames asked."""
    text = (FARM / "opencue-job.xml").read_text().replace("@FRAMES@", "1-20x2")
    layer = next(
        layer
        for layer in ElementTree.fromstring(text.encode()).iter("layer")
        if layer.get("name") == "render"
    )
    frames = parse_frame_range(layer.findtext("range"), 20)
    lines = _opencue_commands(layer, frames)
    chunks = [line[line.index("--frames") + 1] for line in lines]
    assert chunks == ["1-15x2", "17-19x2"]
    assert [f for chunk in chunks for f in parse_frame_range(chunk, 20)] == list(range(1, 20, 2))
