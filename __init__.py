"""bubble-render: rising, swinging, coalescing underwater air bubbles rendered photoreally.

Stages, each runnable and testable without the next::

    scene file -> validated config (scene) -> simulation states (sim) -> meshes (sim.mesh)
               -> Mitsuba scene (render) -> images on disk (render.images)

The Python API (``docs/api.md``)::

    scene = bubble_render.load_scene("scenes/default.yaml")
    for frame, bubbles in bubble_render.simulate(scene): ...
    meshes = bubble_render.build_meshes(bubbles, profile_points=45, segments=36)
    for done in bubble_render.render_frames(scene, frames=[1, 2]): ...  # rendered by now
    for images in bubble_render.render_images(scene, frames=[1]): ...  # in memory, no files

Its names load what they need when first used, so ``import bubble_render`` stays quick.
(``render_frames``, not ``render``: ``bubble_render.render`` is the renderer's package.)
"""

from importlib import import_module

__version__ = "0.4.0"

#: the API's names, and the module each comes from
_API = {
    "BubbleMesh": "bubble_render.sim.bubble_mesh",
    "Bubbles": "bubble_render.sim.bubbles",
    "FrameDone": "bubble_render.stages",
    "FrameImages": "bubble_render.render.passes",
    "Scene": "bubble_render.scene",
    "SceneError": "bubble_render.errors",
    "build_meshes": "bubble_render.sim.mesh",
    "load_scene": "bubble_render.scene_file",
    "render_frames": "bubble_render.api",
    "render_frames_iter": "bubble_render.api",
    "render_images": "bubble_render.api",
    "replated": "bubble_render.render.passes",
    "simulate": "bubble_render.api",
    "with_overrides": "bubble_render.scene_file",
}

__all__ = ["__version__", *sorted(_API)]


def __getattr__(name: str):
    if name in _API:
        return getattr(import_module(_API[name]), name)
    raise AttributeError(f"module 'bubble_render' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted({*globals(), *_API})
