"""bubble-render: rising, swinging, coalescing underwater air bubbles rendered photoreally.

Stages, each runnable and testable without the next::

    scene file -> validated config (scene) -> simulation states (sim) -> meshes (sim.mesh)
               -> Mitsuba scene (render) -> images on disk (render.images)
"""

__version__ = "0.1.0"
