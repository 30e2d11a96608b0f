"""Equal-noise frame time against an earlier commit's renderer, on the same meshes.

Run by hand from the repository root:
``.venv/bin/python benchmarks/before_after.py [--commit bd1a8e3] [--frames 1,26,48]``
(about 4 minutes on 2 cores, the 2048-spp references aside; it reuses
`benchmarks/rendering.py`'s, cached in the temporary folder).

``bd1a8e3`` is the renderer before "render only where the bubbles are": Mitsuba's own
integrator over every pixel of the frame. The commit is checked out into a temporary worktree
and imported from there in a process of its own; it must have this one's
``SequenceRenderer(scene, camera, plate, sky, variant).render(meshes, seed)`` and
``BubbleMesh(bubble_id, vertices, faces, normals)`` (bd1a8e3 and later do).

Method: the meshes of the default scene's frames are built once, by this commit (the earlier
commit's simulator may differ in the last digits), and both renderers render them with their
own default scene (the same but for spp) at a fixed spp, llvm_ad_rgb, the fastest of three
warm renders. Noise is the RMSE
over the bubble pixels against this commit's 2048-spp reference (samples of its own). The
figures: the earlier renderer at 64 and 256 spp; this one at 16, 24, 32, 64 spp and at the
default scene's own setting; the time this one takes to the earlier one's 64-spp noise,
interpolated log-log between the two spp around it (the 16-spp time where even 16 spp is
less noisy: the speed-up is then a lower bound; none where even 64 spp is noisier), and the
speed-up that gives. The earlier commit's ``benchmarks/rendering.py`` must have ``_renderer``
and import ``load_scene``.
"""

from __future__ import annotations

import argparse
import itertools
import json
import sys
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
BEFORE = (64, 256)
NOW = (16, 24, 32, 64)

#: the program each renderer runs on the exported meshes: times and RMSE per setting
MEASURE = """
import json, sys, time
import numpy as np
sys.path.insert(0, sys.argv[1])
import rendering
try:
    from bubble_render.scene_file import with_overrides
except ImportError:  # a commit from before the scene file's reader had a module of its own
    from bubble_render.scene import with_overrides
from bubble_render.sim.mesh import BubbleMesh
from bubble_render.render.variant import choose_variant
job = json.loads(sys.argv[2])
variant = choose_variant("llvm_ad_rgb").variant
results = {}
for frame in job["frames"]:
    stored = np.load(job["meshes"][str(frame)])
    meshes = [
        BubbleMesh(int(stored[f"id{i}"]), stored[f"v{i}"], stored[f"f{i}"], stored[f"n{i}"])
        for i in range(int(stored["count"]))
    ]
    reference = np.load(job["references"][str(frame)])["image"]
    covered = reference[..., 3] > 0.01
    scene = rendering.load_scene(job["scene"])
    scene = with_overrides(scene, {"output.directory": job["folder"]})
    for name, overrides in job["settings"]:
        renderer = rendering._renderer(with_overrides(scene, overrides), variant)
        renderer.render(meshes, seed=int(stored["seed"]) + 1)
        best = float("inf")
        for _ in range(3):
            start = time.perf_counter()
            image = renderer.render(meshes, seed=int(stored["seed"])).image
            best = min(best, time.perf_counter() - start)
        error = (image[..., :3] - reference[..., :3])[covered]
        results[f"{frame} {name}"] = (best, float(np.sqrt(np.mean(error**2))))
print(json.dumps(results))
"""


def _export(frames, folder: Path) -> dict[str, str]:
    """This commit's meshes of the default scene's `frames`, one .npz each, with the seed."""
    sys.path.insert(0, str(ROOT / "benchmarks"))
    import rendering

    paths = {}
    for frame in frames:
        _, meshes, seed = rendering._default_frame(frame)
        arrays: dict[str, object] = {"count": len(meshes), "seed": seed}
        for i, mesh in enumerate(meshes):
            arrays.update({f"id{i}": mesh.bubble_id, f"v{i}": mesh.vertices, f"f{i}": mesh.faces})
            arrays[f"n{i}"] = mesh.normals
        path = folder / f"meshes-{frame}.npz"
        np.savez(path, **arrays)
        paths[str(frame)] = str(path)
    return paths


def _references(frames, folder: Path) -> dict[str, str]:
    """This commit's 2048-spp reference of each frame (`rendering._reference`'s cache)."""
    import rendering

    from bubble_render.render.variant import choose_variant

    variant = choose_variant("llvm_ad_rgb").variant
    paths = {}
    for frame in frames:
        scene, meshes, _ = rendering._default_frame(frame)
        reference = rendering._reference(scene, meshes, variant, frame)
        path = folder / f"reference-{frame}.npz"
        np.savez(path, image=reference.image)
        paths[str(frame)] = str(path)
    return paths


def _time_at(noise: float, ladder: list[tuple[int, float, float]]) -> float:
    """Seconds to `noise` along (spp, seconds, RMSE) `ladder`, log-log between its neighbours;
    the first rung's time where it is already less noisy."""
    ladder = sorted(ladder)
    if ladder[0][2] <= noise:
        return ladder[0][1]
    for (_, s0, r0), (_, s1, r1) in itertools.pairwise(ladder):
        if r1 <= noise <= r0:
            share = np.log(r0 / noise) / np.log(r0 / r1)
            return float(np.exp(np.log(s0) + share * np.log(s1 / s0)))
    return float("nan")


def _cell(measured) -> str:
    seconds, noise = measured
    return f"{seconds:.3f} / {noise:.4f}"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--commit", default="bd1a8e3")
    parser.add_argument("--frames", default="1,26,48")
    arguments = parser.parse_args()
    frames = [int(f) for f in arguments.frames.split(",")]
    sys.path.insert(0, str(ROOT / "benchmarks"))
    from worktree import checked_out, run_with_package

    from bubble_render.scene_file import load_scene

    default = load_scene(ROOT / "scenes" / "default.yaml").render
    with tempfile.TemporaryDirectory() as folder_name:
        folder = Path(folder_name)
        job = {
            "frames": frames,
            "meshes": _export(frames, folder),
            "references": _references(frames, folder),
            "folder": str(folder / "out"),
        }
        with checked_out(arguments.commit, folder / "before") as worktree:
            # its own default scene: the earlier one knows no `render.noise`
            fixed = [(f"{spp}", {"render.spp": spp}) for spp in BEFORE]
            scene = str(worktree / "scenes" / "default.yaml")
            job_before = json.dumps({**job, "scene": scene, "settings": fixed})
            before = run_with_package(worktree, MEASURE, str(worktree / "benchmarks"), job_before)
        settings = [(f"{spp}", {"render.spp": spp, "render.noise": None}) for spp in NOW]
        settings.append(("default", {"render.spp": default.spp, "render.noise": default.noise}))
        scene = str(ROOT / "scenes" / "default.yaml")
        job_now = json.dumps({**job, "scene": scene, "settings": settings})
        now = run_with_package(ROOT, MEASURE, str(ROOT / "benchmarks"), job_now)
    print(f"before: {arguments.commit}, every pixel; now: this commit (llvm, seconds and RMSE)")
    print(f"   {'frame':>5}" + "".join(f"{f'before {spp}':>18}" for spp in BEFORE), end="")
    print("".join(f"{f'now {spp}':>16}" for spp in NOW) + f"{'now default':>18}", end="")
    print(f"{'now at before 64':>18}{'speed-up':>10}")
    for frame in frames:
        row = f"   {frame:>5}"
        row += "".join(f"{_cell(before[f'{frame} {spp}']):>18}" for spp in BEFORE)
        row += "".join(f"{_cell(now[f'{frame} {spp}']):>16}" for spp in NOW)
        row += f"{_cell(now[f'{frame} default']):>18}"
        seconds, noise = before[f"{frame} 64"]
        reach = _time_at(noise, [(spp, *now[f"{frame} {spp}"]) for spp in NOW])
        row += f"{reach:>18.3f}{seconds / reach:>9.2f}x"
        print(row)


if __name__ == "__main__":
    main()
