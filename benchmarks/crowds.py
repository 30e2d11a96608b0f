"""Figures of crowds: what a frame of 10 to 10 000 live bubbles costs, and the kernels of a stream.

Run by hand from the repository root: ``.venv/bin/python benchmarks/crowds.py`` (a few minutes
on 2 cores).

1. Crowds: random bubbles of radius 0.1-0.2 at one density (the region grows with the count),
   paper mode, meshes to their size on screen (``mesh.level_of_detail``), 640x360 at 16 spp,
   through the pipeline: for frame 3 the seconds of the simulation (frames 1-3), the meshes,
   the render (geometry update and tracer) and the writing, and the process' peak memory
   (each count in a process of its own); then the growth from 1 000 to 10 000.
2. Stream: the kernels a 200-frame stream from a source launches while its count grows: the
   tracer's, all of them, and those compiled anew.
3. Geometry: 1 000 random bubbles at 320x180 (the issue's setting), with and without level of
   detail: frame 3's meshes (the mesher's cache holding frame 2's, as in a run) and its geometry
   update (the renderer's `set_bubbles`: vertex, normal and face buffers and Embree's rebuild of
   the one bubble mesh), each the median of 3, with the triangles updated.
4. Instancing, the road not taken: one sphere template (45 x 36) in a Mitsuba shapegroup and 10,
   100, 1 000 instances of it; seconds to move every instance (transforms and update) and of a
   320x180, 4-spp render with Mitsuba's own path tracer after it, median of 3. The moves are
   cheap; the render is not: each shape is a callable of the JIT's shape dispatch, traced anew for
   every kernel, so its cost grows with the instances.

Sections by name (``crowds stream geometry instancing``), all by default.
"""

from __future__ import annotations

import json
import resource
import statistics
import subprocess
import sys
import tempfile
import time

import numpy as np

COUNTS = (10, 100, 1000, 10000)


def _crowd(count: int, folder: str, resolution=(640, 360), level_of_detail=True):
    from bubble_render.scene import Scene

    side = float(np.sqrt(count))
    return Scene.model_validate(
        {
            "version": 1,
            "seed": 3,
            "frames": {"count": 3},
            "bubbles": {
                "random": {
                    "count": count,
                    "radius": [0.1, 0.2],
                    "region": [[-side, -side], [side, side]],
                }
            },
            "simulation": {"contour_points": 48, "bottom": -side - 5, "surface": side + 50},
            "mesh": {"level_of_detail": level_of_detail},
            "render": {"resolution": list(resolution), "spp": 16},
            "output": {"directory": folder},
        }
    )


def measure(count: int) -> dict:
    """One count's figures, in this process."""
    from bubble_render.pipeline import run
    from bubble_render.render.variant import choose_variant
    from bubble_render.sim import simulate

    with tempfile.TemporaryDirectory() as folder:
        scene = _crowd(count, folder)
        start = time.perf_counter()
        for _ in simulate.frames(scene, np.random.default_rng(scene.seed)):
            pass
        simulation = time.perf_counter() - start
        variant = choose_variant("auto").variant
        done = list(run(scene, [1, 2, 3], "all", variant))[-1]
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    return {"bubbles": done.bubbles, "simulation": simulation, **done.timings, "peak": peak}


def crowds() -> None:
    results = {}
    for count in COUNTS:
        child = subprocess.run(
            [sys.executable, __file__, "--count", str(count)],
            check=True,
            capture_output=True,
            text=True,
        )
        results[count] = json.loads(child.stdout.splitlines()[-1])
        figures = results[count]
        print(
            f"crowd of {count}: {figures['bubbles']} live in frame 3; simulation (3 frames) "
            f"{figures['simulation']:.2f} s, meshes {figures['mesh']:.2f} s, render "
            f"{figures['render']:.2f} s (tracer {figures['mitsuba']:.2f} s), write "
            f"{figures['write']:.2f} s, peak memory {figures['peak']:.0f} MB"
        )
    small, large = results[1000], results[10000]
    print(
        f"crowd from 1 000 to 10 000: render {large['render'] / small['render']:.1f}x "
        f"(target <= 5x), peak memory {large['peak'] / 1024:.2f} GB (target <= 4 GB)"
    )


def stream() -> None:
    from bubble_render.pipeline import run
    from bubble_render.render.variant import choose_variant, set_variant
    from bubble_render.scene import Scene

    source = {
        "name": "stone",
        "shape": "box",
        "center": [0.0, -1.5],
        "size": [3.0, 0.6],
        "rate": 0.4,
        "burst": 3,
        "radius": {"distribution": "uniform", "range": [0.08, 0.12]},
    }
    with tempfile.TemporaryDirectory() as folder:
        scene = Scene.model_validate(
            {
                "version": 1,
                "frames": {"count": 200},
                "bubbles": {"sources": [source]},
                "simulation": {"contour_points": 24, "bottom": -4.0, "surface": 1.5},
                "render": {
                    "resolution": [160, 90],
                    "spp": 4,
                    "camera": {"position": [0, 0, 9], "target": [0, 0, 0]},
                },
                "output": {"directory": folder, "formats": ["exr"], "meshes": False},
            }
        )
        variant = choose_variant("auto").variant
        set_variant(variant)  # drjit's backend up before its history is switched on
        import drjit as dr  # after bubble-render has pointed it at a working libLLVM

        dr.set_flag(dr.JitFlag.KernelHistory, True)
        dr.kernel_history()
        live = [done.bubbles for done in run(scene, list(range(1, 201)), "all", variant)]
        history = dr.kernel_history()
    jit = [kernel for kernel in history if kernel["type"] == dr.KernelType.JIT]
    tracers = {kernel["hash"] for kernel in jit if kernel["operation_count"] > 500}
    built = sum(1 for kernel in jit if not kernel["cache_hit"] and not kernel["cache_disk"])
    print(
        f"stream of 200 frames: {min(live)} to {max(live)} live bubbles; tracer kernels "
        f"{len(tracers)}; JIT kernels launched {len(jit)}, of {len({k['hash'] for k in jit})} "
        f"kinds, {built} compiled anew (neither in memory nor in the disk cache)"
    )


def geometry() -> None:
    from bubble_render.render.variant import choose_variant

    variant = choose_variant("auto").variant
    for level_of_detail in (True, False):
        count, triangles, meshes, update = _geometry(level_of_detail, variant)
        print(
            f"geometry of {count} bubbles, 320x180, level of detail "
            f"{'on' if level_of_detail else 'off'}: {triangles} triangles; meshes {meshes:.2f} s "
            f"(target <= 1 s), geometry update {update:.2f} s (target <= 0.2 s)"
        )


def _geometry(level_of_detail: bool, variant: str):
    """Frame 3 of 1 000 bubbles at 320x180: its bubbles and triangles, and the medians of its
    meshes' and its geometry update's seconds."""
    from bubble_render.render.camera import default_camera
    from bubble_render.render.lighting import environment_pixels
    from bubble_render.render.plate import underwater_plate
    from bubble_render.render.sequence import SequenceRenderer
    from bubble_render.render_loop import mesh_resolutions
    from bubble_render.sim import simulate
    from bubble_render.sim.mesh import build_meshes

    scene = _crowd(1000, tempfile.gettempdir(), (320, 180), level_of_detail)  # writes nothing
    states = dict(simulate.frames(scene, np.random.default_rng(scene.seed)))
    camera = default_camera(scene, list(states.values()))
    plate = underwater_plate(320, 180)
    sky = environment_pixels(scene, plate, camera)
    renderer = SequenceRenderer(scene, camera, plate, sky, variant)

    def meshed(frame, cache):
        resolutions = mesh_resolutions(scene, camera, states[frame])
        mesh = scene.mesh
        return build_meshes(
            states[frame], mesh.profile_points, mesh.segments, resolutions=resolutions, cache=cache
        )

    mesh_seconds, update_seconds = [], []
    for _ in range(3):
        cache: dict = {}
        renderer.set_bubbles(meshed(2, cache))
        start = time.perf_counter()
        meshes = meshed(3, cache)
        mesh_seconds.append(time.perf_counter() - start)
        start = time.perf_counter()
        renderer.set_bubbles(meshes)
        update_seconds.append(time.perf_counter() - start)
    triangles = sum(len(mesh.faces) for mesh in meshes)
    return (
        len(meshes),
        triangles,
        statistics.median(mesh_seconds),
        statistics.median(update_seconds),
    )


def instancing() -> None:
    from bubble_render.render.variant import choose_variant, set_variant
    from bubble_render.sim.bubbles import Bubbles
    from bubble_render.sim.mesh import build_meshes

    set_variant(choose_variant("auto").variant)
    import drjit as dr
    import mitsuba as mi

    # a round bubble's mesh is the sphere template, scaled to its volume
    (template,) = build_meshes(Bubbles.circles(np.zeros((1, 2)), np.ones(1), 90), 45, 36)
    vertices, faces, normals = template.vertices, template.faces, template.normals
    bubble = mi.Properties()  # the bubbles' own dielectric: air inside, water outside
    bubble["bsdf"] = mi.load_dict({"type": "dielectric", "int_ior": "air", "ext_ior": "water"})
    sphere = mi.Mesh("sphere", len(vertices), len(faces), props=bubble, has_vertex_normals=True)
    buffers = mi.traverse(sphere)
    buffers["vertex_positions"] = mi.Float(vertices.astype(np.float32).ravel())
    buffers["vertex_normals"] = mi.Float(normals.astype(np.float32).ravel())
    buffers["faces"] = mi.UInt32(faces.astype(np.uint32).ravel())
    buffers.update()
    rng = np.random.default_rng(0)
    for count in (10, 100, 1000):
        description = {
            "type": "scene",
            "integrator": {"type": "path", "max_depth": 8},
            "sensor": {
                "type": "perspective",
                "fov": 40,
                "to_world": mi.ScalarTransform4f().look_at([0, 0, 60], [0, 0, 0], [0, 1, 0]),
                "film": {"type": "hdrfilm", "width": 320, "height": 180},
            },
            "sky": {"type": "constant"},
            "template": {"type": "shapegroup", "sphere": sphere},
        }
        for index in range(count):
            description[f"bubble{index}"] = {
                "type": "instance",
                "shape": {"type": "ref", "id": "template"},
                "to_world": mi.ScalarTransform4f().translate(rng.uniform(-20, 20, 3).tolist()),
            }
        scene = mi.load_dict(description)
        params = mi.traverse(scene)
        names = params.keys()
        keys = [name for name in names if name.startswith("bubble")]
        dr.eval(mi.render(scene, spp=4))  # the kernel compiled once
        moves, renders = [], []
        for _ in range(3):
            start = time.perf_counter()
            for key in keys:
                params[key] = mi.Transform4f().translate(rng.uniform(-20, 20, 3).tolist())
            params.update()
            moves.append(time.perf_counter() - start)
            start = time.perf_counter()
            dr.eval(mi.render(scene, spp=4))
            renders.append(time.perf_counter() - start)
        print(
            f"instancing, {count} instances of one {len(faces)}-triangle sphere: moving them "
            f"{statistics.median(moves):.3f} s, a 320x180 4-spp render "
            f"{statistics.median(renders):.3f} s"
        )


SECTIONS = {"crowds": crowds, "stream": stream, "geometry": geometry, "instancing": instancing}

if __name__ == "__main__":
    if "--count" in sys.argv:
        print(json.dumps(measure(int(sys.argv[sys.argv.index("--count") + 1]))))
    else:
        asked = sys.argv[1:] or list(SECTIONS)
        for name in asked:
            if name not in SECTIONS:
                sys.exit(f"{name!r} is not a valid option, must be one of {', '.join(SECTIONS)}")
        for name in asked:
            SECTIONS[name]()
