"""Tori: the tube radius from the principal curvatures, the centre circle, the refit."""
