"""houghcore: the headless core of hough-simplify.

Simplify triangle meshes by replacing regions with spheres found by a Hough transform of
face-normal lines ("3D Model Simplification through Elementary Geometric Structures using
Hough Transform"). No GUI import anywhere in this package.
"""
__version__ = "0.1.0"
