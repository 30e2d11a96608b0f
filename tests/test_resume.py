"""Resume and whole frames: the manifest, skipped frames, killed runs, runs side by side."""

from __future__ import annotations

import json
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from manifests import BLURRED_SCENE, checksums, whole

from bubble_render import hashes
from bubble_render.cli import run
from bubble_render.files import remove_stale, staged_path
from bubble_render.manifest import MANIFEST
from bubble_render.render.images import read_exr

#: a sequence long enough to be killed in the middle of, quick per frame
SCENE = """\
version: 1
seed: 3
frames: {count: 12}
bubbles:
  placed:
    - {center: [-0.7, -0.5], radius: 0.45}
    - {center: [0.6, -0.2], radius: 0.4}
render: {resolution: [32, 20], spp: 2, max_depth: 6, camera: {position: [0, 0, 8]}}
output: {directory: OUT}
"""


def _manifest(folder: Path) -> dict:
    return json.loads((folder / MANIFEST).read_text())["frames"]


def _cli(scene: Path, *flags: str) -> subprocess.Popen:
    return subprocess.Popen(
        [sys.executable, "-m", "bubble_render.cli", str(scene), *flags],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )


def test_a_rerun_skips_every_whole_frame_and_says_so(write_scene, tmp_path, capsys):
    scene = write_scene(SCENE)
    assert run([str(scene), "--frames", "1-4"]) == 0
    out = tmp_path / "out"
    before = {path: path.stat().st_mtime_ns for path in out.rglob("*.exr")}
    capsys.readouterr()
    assert run([str(scene), "--frames", "1-4"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert [line.split()[:3] for line in lines if line.startswith("FRAME")] == [
        ["FRAME", str(frame), "SKIPPED"] for frame in range(1, 5)
    ]
    assert "4 skipped (up to date)" in lines[-1]
    assert {path: path.stat().st_mtime_ns for path in out.rglob("*.exr")} == before
    assert whole(out)


def test_overwrite_renders_again_to_the_same_bytes(write_scene, tmp_path, capsys):
    scene = write_scene(SCENE)
    assert run([str(scene), "--frames", "2-3"]) == 0
    first = checksums(tmp_path / "out")
    capsys.readouterr()
    assert run([str(scene), "--frames", "2-3", "--overwrite"]) == 0
    assert capsys.readouterr().out.count(" DONE ") == 2
    assert checksums(tmp_path / "out") == first  # EXR, PNG and PLY, byte for byte


def test_a_new_look_renders_again_and_a_damaged_frame_alone_is_redone(
    write_scene, tmp_path, capsys
):
    scene = write_scene(SCENE)
    out = tmp_path / "out"
    assert run([str(scene), "--frames", "1-3"]) == 0
    capsys.readouterr()
    assert run([str(scene), "--frames", "1-3", "--spp", "3"]) == 0  # another look
    assert capsys.readouterr().out.count(" DONE ") == 3
    looks = {entry["render_hash"] for entry in _manifest(out).values()}
    assert (
        len(looks) == 1
        and read_exr(out / "bubbles.0002.exr")[0].getattribute("bubble_render:spp") == 3
    )
    damaged = out / "bubbles.0002.exr"
    damaged.write_bytes(damaged.read_bytes()[:-100])  # a truncated copy, say
    (out / "bubbles.0003.png").unlink()
    assert run([str(scene), "--frames", "1-3", "--spp", "3"]) == 0
    printed = capsys.readouterr().out
    assert "FRAME 1 SKIPPED" in printed
    assert "FRAME 2 DONE" in printed and "FRAME 3 DONE" in printed
    assert whole(out)


def test_a_frame_corrupted_in_place_at_the_same_size_is_redone(write_scene, tmp_path, capsys):
    """A frame whose bytes changed but not its size (a bad block, a stray write) is not whole:
    its checksum, not only its size, is held to the manifest's."""
    scene = write_scene(SCENE)
    out = tmp_path / "out"
    assert run([str(scene), "--frames", "1-2"]) == 0
    damaged = out / "bubbles.0002.exr"
    data = bytearray(damaged.read_bytes())
    data[len(data) // 2] ^= 0xFF  # one byte flipped, the size kept
    damaged.write_bytes(bytes(data))
    capsys.readouterr()
    assert run([str(scene), "--frames", "1-2"]) == 0
    printed = capsys.readouterr().out
    assert "FRAME 1 SKIPPED" in printed and "FRAME 2 DONE" in printed
    assert whole(out)


def test_every_file_of_a_frame_reaches_the_disk_before_it_is_renamed_into_place(
    write_scene, tmp_path, monkeypatch
):
    """A frame's files are flushed to disk (fsync) before any rename puts them in place, so a
    crash after the rename never leaves a named file whose bytes were still in the page cache:
    for each file the frame's manifest lists, the chain of renames that put it there starts
    from a file fsync'ed before the first of them."""
    events: list[tuple] = []
    fsync, replace = os.fsync, os.replace

    def recording_fsync(handle):
        events.append(("fsync", os.path.realpath(f"/proc/self/fd/{handle}")))
        return fsync(handle)

    def recording_replace(source, target):
        events.append(("replace", os.path.realpath(source), os.path.realpath(target)))
        return replace(source, target)

    monkeypatch.setattr(os, "fsync", recording_fsync)
    monkeypatch.setattr(os, "replace", recording_replace)
    scene = write_scene(SCENE)
    assert run([str(scene), "--frames", "1"]) == 0
    out = tmp_path / "out"
    listed = [out / name for name in _manifest(out)["1"]["files"]]
    assert len(listed) >= 3  # the EXR, the PNG, the mesh
    for final in listed:
        path, first_rename = os.path.realpath(final), None
        for index in range(len(events) - 1, -1, -1):  # back along the renames that made it
            event = events[index]
            if event[0] == "replace" and event[2] == path:
                path, first_rename = event[1], index
        assert first_rename is not None, final
        flushed = [i for i, event in enumerate(events) if event == ("fsync", path)]
        assert flushed and flushed[0] < first_rename, final


def test_files_without_their_manifest_entry_are_not_a_whole_frame(write_scene, tmp_path, capsys):
    """A run killed between a frame's renames and its entry leaves files and no entry."""
    scene = write_scene(SCENE)
    out = tmp_path / "out"
    assert run([str(scene), "--frames", "1-2"]) == 0
    document = json.loads((out / MANIFEST).read_text())
    del document["frames"]["2"]
    (out / MANIFEST).write_text(json.dumps(document))
    capsys.readouterr()
    assert run([str(scene), "--frames", "1-2"]) == 0
    printed = capsys.readouterr().out
    assert "FRAME 1 SKIPPED" in printed and "FRAME 2 DONE" in printed
    assert set(_manifest(out)) == {"1", "2"}


def test_the_scene_hash_is_of_the_scene_as_validated(write_scene, tmp_path):
    plain = write_scene(SCENE)
    reworded = write_scene("# the same scene, written otherwise\n" + SCENE, name="other.yaml")
    digests = [
        hashes.scene_hash(pipeline_scene)
        for pipeline_scene in (
            _loaded(plain),
            _loaded(reworded),
            _loaded(plain, {"output.directory": str(tmp_path / "elsewhere")}),
            _loaded(plain, {"render.spp": 3}),
        )
    ]
    assert digests[0] == digests[1] == digests[2]  # comments and where the files go do not count
    assert digests[3] != digests[0]  # an override does


def test_the_simulation_hash_follows_what_moves_the_bubbles_and_only_that(write_scene):
    """The water's motion moves the bubbles, so it keys the simulation files; the look does
    not."""
    realistic = {
        "simulation.mode": "realistic",
        "bubbles.placed": [{"center": [0, 0], "radius": 0.001}],
    }
    base = write_scene(SCENE, changes=realistic)
    digests = [
        hashes.simulation_hash(_loaded(base, changes))
        for changes in ({}, {"render.spp": 3}, {"world.flow.uniform": [0.01, 0.0, 0.0]})
    ]
    assert digests[0] == digests[1] and digests[2] != digests[0]


def _loaded(path: Path, overrides: dict | None = None):
    from bubble_render.scene_file import load_scene, with_overrides

    return with_overrides(load_scene(path), overrides or {})


def test_render_stage_refuses_simulation_files_of_another_version(write_scene, monkeypatch, capsys):
    scene = write_scene(SCENE)
    assert run([str(scene), "--stage", "sim", "--frames", "1-2"]) == 0
    monkeypatch.setattr(hashes, "__version__", "99.0.0")
    assert run([str(scene), "--stage", "render", "--frames", "1-2"]) == 2
    error = capsys.readouterr().err
    assert "simulation_hash" in error and "--stage sim" in error


def test_frames_of_a_framed_scene_match_the_whole_run(write_scene, tmp_path):
    """The default camera frames the whole sequence, so a chunk renders what a full run does."""
    scene, framed = write_scene(SCENE), ["--set", "render.camera=null"]
    assert run([str(scene), *framed]) == 0
    full_run = checksums(tmp_path / "out")
    chunk = ["--out", str(tmp_path / "chunk"), *framed]
    assert run([str(scene), "--stage", "sim", *chunk]) == 0
    assert run([str(scene), "--stage", "render", "--frames", "5-6", *chunk]) == 0
    assert checksums(tmp_path / "chunk") == {frame: full_run[frame] for frame in ("5", "6")}


#: a camera that dollies across the shot, its keys at the ends
DOLLY = (
    "{keys: [{frame: 1, position: [-0.004, 0, 0.03], target: [0, 0, 0]},"
    " {frame: 10, position: [0.004, 0.001, 0.03], target: [0, 0, 0]}]}"
)


@pytest.mark.parametrize("camera", ["still", "dolly"])
def test_a_blurred_frame_renders_alike_alone_in_a_chunk_a_stepped_range_or_a_resume(
    write_scene, tmp_path, camera
):
    """With the shutter open a frame's blur reaches its neighbours' shapes: a frame rendered
    alone, first or last of a chunk, in a stepped range, by a resumed run, or by the render
    stage over the simulation files of a run of it alone, is the bytes the whole run renders;
    the neighbours are meshed, not rendered. Under a still camera and a moving one (whose
    check for a camera inside a bubble simulates the frames first)."""
    text = BLURRED_SCENE
    if camera == "dolly":
        text = text.replace(
            "camera: {fov: 40, position: [0, 0, 0.03], target: [0, 0, 0]}", f"camera: {DOLLY}"
        )
        assert DOLLY in text
    scene = write_scene(text)
    assert run([str(scene)]) == 0
    whole_run = checksums(tmp_path / "out")
    for name, frames, expected in (
        ("alone", "5", {"5"}),
        ("chunk", "3-4", {"3", "4"}),
        ("stepped", "1-9:4", {"1", "5", "9"}),
    ):
        folder = tmp_path / name
        assert run([str(scene), "--frames", frames, "--out", str(folder)]) == 0
        rendered = checksums(folder)
        assert set(rendered) == expected, name
        assert rendered == {frame: whole_run[frame] for frame in rendered}, name
    # the render stage over the simulation files that the run of frame 5 alone wrote
    again = ["--stage", "render", "--frames", "5", "--out", str(tmp_path / "alone")]
    assert run([str(scene), *again, "--overwrite"]) == 0
    assert checksums(tmp_path / "alone")["5"] == whole_run["5"]
    resumed = tmp_path / "resumed"
    assert run([str(scene), "--frames", "1-4", "--out", str(resumed)]) == 0
    assert run([str(scene), "--out", str(resumed)]) == 0  # frames 5 on, after 4 was done
    assert checksums(resumed) == whole_run


def test_progress_lines_in_open_job_descriptions_and_tractors_syntax(write_scene, capsys):
    scene = write_scene(SCENE)
    assert run([str(scene), "--frames", "1-4", "--progress", "openjd"]) == 0
    # the Open Job Description runtime's own pattern (openjd-sessions' ActionMonitoringFilter)
    lines = capsys.readouterr().out.splitlines()
    progress = [float(m[1]) for m in map(re.compile(r"^openjd_progress: (.+)$").match, lines) if m]
    assert progress == [25.0, 50.0, 75.0, 100.0]
    assert run([str(scene), "--frames", "1-4", "--progress", "tractor"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert [line for line in lines if line.startswith("TR_PROGRESS")] == [
        "TR_PROGRESS 25%",
        "TR_PROGRESS 50%",
        "TR_PROGRESS 75%",
        "TR_PROGRESS 100%",
    ]


def test_a_killed_run_resumes_to_the_frames_of_an_uninterrupted_one(write_scene, tmp_path):
    scene = write_scene(SCENE)
    reference = tmp_path / "reference"
    assert run([str(scene), "--out", str(reference)]) == 0
    process = _cli(scene)
    for line in process.stdout:  # kill -9 while frames are being written
        if line.startswith("FRAME 4 DONE"):
            break
    process.send_signal(signal.SIGKILL)
    process.wait(timeout=60)
    out = tmp_path / "out"
    resumed = _cli(scene)
    printed, errors = resumed.communicate(timeout=300)
    assert resumed.returncode == 0, errors
    assert "FRAME 1 SKIPPED" in printed and printed.count(" DONE ") < 12
    assert checksums(out) == checksums(reference)
    assert whole(out)


def test_two_runs_into_one_folder_both_finish_with_every_frame_whole(write_scene, tmp_path):
    scene = write_scene(SCENE)
    runs = [_cli(scene, "--frames", frames) for frames in ("1-8", "5-12")]
    for process in runs:
        _, errors = process.communicate(timeout=300)
        assert process.returncode == 0, errors
    out = tmp_path / "out"
    assert sorted(map(int, _manifest(out))) == list(range(1, 13))
    assert whole(out)


def test_a_dead_processs_temporaries_are_removed_and_a_live_ones_kept(tmp_path):
    mine = staged_path(tmp_path / "bubbles.0001.exr")
    child = subprocess.run(
        [
            sys.executable,
            "-c",
            "import sys; from bubble_render.files import staged_path; "
            "print(staged_path(sys.argv[1]))",
            str(tmp_path / "meshes" / "frame.0001.ply"),
        ],
        capture_output=True,
        text=True,
        check=True,
    )
    left = Path(child.stdout.strip())
    assert left.exists() and str(os.getpid()) not in left.name
    for _ in range(50):  # its process id is gone once the child is reaped
        removed = remove_stale(tmp_path)
        if removed:
            break
        time.sleep(0.1)
    assert removed == [left] and not left.exists()
    assert mine.exists()


@pytest.mark.parametrize("stop", [signal.SIGINT, signal.SIGTERM])
def test_a_stopped_run_commits_the_frame_it_was_writing(write_scene, tmp_path, stop):
    scene = write_scene(SCENE)
    process = _cli(scene)
    for line in process.stdout:
        if line.startswith("FRAME 2 DONE"):
            break
    process.send_signal(stop)
    process.communicate(timeout=60)
    assert process.returncode == 128 + stop
    out = tmp_path / "out"
    assert whole(out)
    assert len(list(out.glob("bubbles.*.exr"))) == len(_manifest(out)) >= 2


def test_frames_are_as_readable_as_any_file_the_process_makes(write_scene, tmp_path):
    """mkstemp makes temporaries private; the frames renamed from them must not stay so."""
    assert run([str(write_scene(SCENE)), "--frames", "1"]) == 0
    umask = os.umask(0)
    os.umask(umask)
    out = tmp_path / "out"
    for name in checksums(out)["1"]:
        assert (out / name).stat().st_mode & 0o777 == 0o666 & ~umask, name
    assert (out / MANIFEST).stat().st_mode & 0o777 == 0o666 & ~umask


def _plant_manifest(out: Path, damage: str, outside: Path) -> None:
    """A damaged manifest (or what stands in its place) in the output folder `out`."""
    path = out / MANIFEST
    header = '{"format": "bubble-render-manifest", "version": 1, "frames": '
    if damage == "entries of the wrong types":
        path.write_text(
            header + '{"1": "whole", "2": {"render_hash": 5, "seconds": "1", "files": []}, '
            '"x": {}, "-3": null}}'
        )
    elif damage == "frames a list":
        path.write_text(header + "[1, 2]}")
    elif damage == "nested 100 000 deep":
        path.write_text(header + "[" * 100_000 + "]" * 100_000 + "}")
    elif damage == "a link to /dev/zero":
        path.symlink_to("/dev/zero")
    elif damage == "a link to a file outside":
        outside.write_text(header + "{}}")
        path.symlink_to(outside)
    elif damage == "a FIFO":
        os.mkfifo(path)
    elif damage == "a sparse 10 GB file":
        with open(path, "wb") as stream:
            stream.truncate(10 << 30)
    elif damage == "not UTF-8":
        path.write_bytes(b"\xff\xfe" + b"\x00" * 64)


@pytest.mark.parametrize(
    "damage",
    [
        "entries of the wrong types",
        "frames a list",
        "nested 100 000 deep",
        "a link to /dev/zero",
        "a link to a file outside",
        "a FIFO",
        "a sparse 10 GB file",
        "not UTF-8",
    ],
)
def test_a_damaged_manifest_only_means_the_frames_render_again(write_scene, tmp_path, damage):
    """README: a manifest that cannot be read means its frames render again; the next commit
    writes a whole one in its place (over a link, the link: what it points at stays)."""
    scene = write_scene(SCENE)
    out = tmp_path / "out"
    out.mkdir()
    outside = tmp_path / "elsewhere.json"
    _plant_manifest(out, damage, outside)
    before = outside.read_bytes() if outside.exists() else None
    assert run([str(scene), "--frames", "1-2"]) == 0
    assert not (out / MANIFEST).is_symlink()
    assert sorted(_manifest(out)) == ["1", "2"]
    assert whole(out)
    if before is not None:
        assert outside.read_bytes() == before


def test_a_temporary_of_an_impossible_process_id_is_cleared_not_a_crash(write_scene, tmp_path):
    """A temporary named for a process id no system has (20 digits) was left by nothing that
    runs: it is removed as stale, and the run goes on."""
    scene = write_scene(SCENE)
    out = tmp_path / "out"
    out.mkdir()
    real = staged_path(out / "bubbles.0001.exr")
    host_and_pid = re.search(r"\.([A-Za-z0-9_]+)-(\d+)\.", real.name)
    assert host_and_pid is not None
    planted = out / real.name.replace(f"-{host_and_pid[2]}.", "-" + "9" * 20 + ".")
    planted.write_bytes(b"half a frame")
    real.unlink()
    assert run([str(scene), "--frames", "1"]) == 0
    assert not planted.exists()
    assert whole(out)


@pytest.mark.parametrize(
    ("name", "stage"),
    [
        ("bubbles.####", "bubbles.usd"),
        ("shot_%04d", "shot.usd"),
        ("sub/####", "sub/bubbles.usd"),
        ("sub/take-####", "sub/take.usd"),
        ("####", "bubbles.usd"),
    ],
)
def test_the_usd_stage_is_named_for_the_frames_beside_them(name, stage):
    from bubble_render.output import usd_path
    from bubble_render.scene_file import parse_scene, with_overrides

    scene = with_overrides(parse_scene(SCENE.replace("OUT", "/out")), output={"name": name})
    assert usd_path(scene) == Path("/out") / stage
