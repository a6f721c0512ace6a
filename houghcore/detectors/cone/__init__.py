"""Cones: the axis Hough of face triples, the apex and half-angle, the refit."""
