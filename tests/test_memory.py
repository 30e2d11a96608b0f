"""A sequence's frames reuse the memory the last one freed (`render.memory`)."""

import os
import subprocess
import sys

import pytest

#: renders frame 26 of the default scene ten times; prints whether the thresholds were taken
#: and the median page faults of the last five frames (the first ones settle the heap)
FRAMES = """
import resource, sys
import numpy as np
from bubble_render.render import memory, sequence
from bubble_render.render.camera import camera_at
from bubble_render.render.plate import underwater_plate
from bubble_render.scene_file import load_scene, with_overrides
from bubble_render.sim import simulate
from bubble_render.sim.mesh import build_meshes

taken = sys.argv[1] == "kept" and memory.keep_freed_memory()
if sys.argv[1] == "handed back":
    sequence.keep_freed_memory = lambda: False  # glibc's own thresholds
scene = load_scene("scenes/default.yaml")
scene = with_overrides(scene, {"render.resolution": [320, 180], "render.spp": 4})
states = simulate.frames(scene, np.random.default_rng(scene.seed))
meshes = build_meshes(next(state for number, state in states if number == 26), 45, 36)
sky = np.full((16, 32, 3), 0.5, dtype=np.float32)
renderer = sequence.SequenceRenderer(
    scene, camera_at(scene), underwater_plate(320, 180), sky, sys.argv[2]
)
faults = []
for _ in range(10):
    before = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
    renderer.render(meshes, seed=1)
    faults.append(resource.getrusage(resource.RUSAGE_SELF).ru_minflt - before)
print(int(taken), np.median(faults[-5:]))
"""


def _faults_per_frame(memory: str, variant: str) -> tuple[bool, float]:
    # the allocator as it comes: settings of the environment's would change what is measured
    environment = {
        name: value
        for name, value in os.environ.items()
        if not name.startswith("MALLOC_") and name != "GLIBC_TUNABLES"
    }
    done = subprocess.run(
        [sys.executable, "-c", FRAMES, memory, variant],
        capture_output=True,
        text=True,
        check=True,
        env=environment,
    )
    taken, faults = done.stdout.split()[-2:]
    return taken == "1", float(faults)


def test_a_sequence_reuses_the_memory_its_last_frame_freed(jit_variant):
    taken, kept = _faults_per_frame("kept", jit_variant)
    if not taken:
        pytest.skip("this C library takes no mallopt thresholds")
    _, handed_back = _faults_per_frame("handed back", jit_variant)
    if handed_back < 300:
        pytest.skip(f"{handed_back:.0f} faults a frame even so (huge pages?): nothing to measure")
    # handed back, each frame's arrays come as fresh pages, faulted in (and zeroed) anew
    assert kept < 0.1 * handed_back, (kept, handed_back)


#: runs the command line it is given; prints the peak resident memory of it, in KiB
PEAK = """
import resource, subprocess, sys
subprocess.run(sys.argv[1:], check=True, stdout=subprocess.DEVNULL)
print(resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss)
"""


@pytest.mark.parametrize(("name", "frames"), [("default", "24-27"), ("realistic-lake", "20-23")])
def test_a_run_peaks_within_a_fifth_of_its_budget(tmp_path, jit_variant, name, frames):
    """The memory `budget.estimate` gives a scene (what `bubble-render` prints, what a farm
    slot is sized by) is within 20 % of the peak resident memory a run of it takes."""
    from bubble_render import budget
    from bubble_render.scene_file import load_scene

    scene_path = f"scenes/{name}.yaml"
    command = [sys.executable, "-m", "bubble_render.cli", scene_path, "--frames", frames]
    command += ["--out", str(tmp_path), "--variant", jit_variant]
    # started from a small process of its own: a child's peak counts the pages it shared with
    # its parent before it ran the program, and this process is large
    done = subprocess.run(
        [sys.executable, "-c", PEAK, *command], capture_output=True, text=True, check=True
    )
    peak = int(done.stdout.split()[-1]) * 1024
    estimated = budget.estimate(load_scene(scene_path), frames=4).bytes
    assert 0.8 * peak <= estimated <= 1.2 * peak, (estimated, peak)
