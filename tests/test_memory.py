"""A sequence's frames reuse the memory the last one freed (`render.memory`)."""

import subprocess
import sys

#: renders frame 26 of the default scene five times and prints the page faults of the last two
FRAMES = """
import resource, sys
import numpy as np
from bubble_render.render import sequence
from bubble_render.render.plate import underwater_plate
from bubble_render.scene import load_scene, with_overrides
from bubble_render.sim import simulate
from bubble_render.sim.mesh import build_meshes

if sys.argv[1] == "handed back":
    sequence.keep_freed_memory = lambda: False  # glibc's own thresholds
scene = load_scene("scenes/default.yaml")
scene = with_overrides(scene, {"render.resolution": [320, 180], "render.spp": 4})
states = simulate.frames(scene, np.random.default_rng(scene.seed))
meshes = build_meshes(next(state for number, state in states if number == 26), 45, 36)
sky = np.full((16, 32, 3), 0.5, dtype=np.float32)
renderer = sequence.SequenceRenderer(
    scene, scene.render.camera, underwater_plate(320, 180), sky, sys.argv[2]
)
faults = []
for _ in range(5):
    before = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
    renderer.render(meshes, seed=1)
    faults.append(resource.getrusage(resource.RUSAGE_SELF).ru_minflt - before)
print(sum(faults[-2:]) / 2)
"""


def _faults_per_frame(memory: str, variant: str) -> float:
    done = subprocess.run(
        [sys.executable, "-c", FRAMES, memory, variant],
        capture_output=True,
        text=True,
        check=True,
    )
    return float(done.stdout.split()[-1])


def test_a_sequence_reuses_the_memory_its_last_frame_freed(jit_variant):
    handed_back = _faults_per_frame("handed back", jit_variant)
    kept = _faults_per_frame("kept", jit_variant)
    # handed back, each frame's arrays come as fresh pages, faulted in (and zeroed) anew
    assert handed_back > 300
    assert kept < 0.05 * handed_back
