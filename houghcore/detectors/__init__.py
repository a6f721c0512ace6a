"""The detection engine and its detectors: sphere, plane, cylinder, cone and torus."""
