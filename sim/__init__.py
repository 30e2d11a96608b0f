"""Simulation and meshes: NDgBCA on closed cubic B-spline contours.

Built on numpy, scipy, shapely and pymeshlab; nothing here imports the renderer, and every stage
takes and returns plain numpy arrays.
"""
