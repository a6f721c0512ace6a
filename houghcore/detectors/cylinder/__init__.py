"""Cylinders: the axis Hough, the circle Hough across the axis, the refit and the gates."""
