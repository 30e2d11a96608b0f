"""The JIT variants' one-pass integrator: radiance and the bubble layers from the same samples.

Wrapping the path tracer, it meets each camera ray's first surface once more and reports, as
AOVs, whether that is a bubble (the coverage) and, weighted by it, the bubble's camera depth, its
normal and its pool slot. Averaged over a pixel's samples these are coverage-premultiplied, so
dividing by the coverage gives the bubble's own values. Traced into the same kernel as the path
tracer, this costs one ray intersection per sample, and the whole sequence compiles one kernel.
"""

from __future__ import annotations

__all__ = ["CHANNELS", "make_layered_integrator"]

#: the AOV channels, in order, after R, G, B
CHANNELS = ("A", "Z", "N.X", "N.Y", "N.Z", "slot")


def make_layered_integrator(inner, forward, slot_table):
    """A `mitsuba.SamplingIntegrator` (the variant set) around `inner`.

    Parameters
    ----------
    inner : mitsuba.SamplingIntegrator
        ``path`` or ``volpath``.
    forward : (3,) float
        The camera's unit viewing direction, for z-depth.
    slot_table : mitsuba.Float
        Pool slot + 1 of each shape, indexed by the shape's registry id (0: not a bubble).
    """
    import drjit as dr
    import mitsuba as mi

    class LayeredIntegrator(mi.SamplingIntegrator):
        def __init__(self):
            super().__init__(mi.Properties())
            self.inner = inner
            self.forward = mi.ScalarVector3f(*forward)
            self.slot_table = slot_table

        def sample(self, scene, sampler, ray, medium=None, active=True):
            first = scene.ray_intersect(mi.Ray3f(ray), active)
            identity = dr.reinterpret_array(mi.UInt32, first.shape)
            slot = dr.gather(mi.Float, self.slot_table, identity, first.is_valid())
            coverage = dr.select(first.is_valid() & (slot > 0), 1.0, 0.0)
            depth = first.t * dr.dot(ray.d, self.forward)
            normal = first.sh_frame.n
            radiance, valid, _ = self.inner.sample(scene, sampler, ray, medium, active)
            layers = [coverage, coverage * depth, coverage * normal.x, coverage * normal.y]
            return radiance, valid, [*layers, coverage * normal.z, coverage * slot]

        def aov_names(self):
            return list(CHANNELS)

        def to_string(self):
            return f"LayeredIntegrator[{self.inner}]"

    return LayeredIntegrator()
