"""Synthetic meshes with known ground truth: spheres, partial spheres, boxes, cylinders, cones,
tori, and machined parts built of them.

Used by the tests (every kind of difficulty the method meets), the benchmarks and the
built-in demo. Each builder returns a :class:`Part`; :func:`combine` concatenates parts and
keeps, per face, which part it came from.

Examples
--------
>>> from houghcore import synthetic
>>> scene = synthetic.combine(synthetic.icosphere(radius=2.0), synthetic.box(center=(4, 0, 0)))
>>> [p.kind for p in scene.parts]
['sphere', 'box']
"""

from houghcore.synthetic._csg import (
    Machined,
    bearing_holder,
    bored_block,
    pocketed_plate,
    polygon_pockets,
    sensor_housing,
)
from houghcore.synthetic._parts import (
    arc_cylinder,
    chamfered_cylinder,
    countersunk_plate,
    demo_figure,
    filleted_block,
    filleted_cylinder,
    half_bumpy_sphere,
    plate_with_holes,
    pocket_grid,
    rounded_plate,
    scan,
    terrain,
)
from houghcore.synthetic._scene import Part, Scene, add_noise, combine, compact, random_rotation, transform, weld
from houghcore.synthetic._shapes import (
    bent_pipe,
    box,
    capsule,
    closed_cylinder,
    cone,
    cylinder,
    disk,
    icosphere,
    open_cylinder,
    plane_sheet,
    sphere_cap,
    torus,
    tube,
    uv_sphere,
)

__all__ = [
    "Machined",
    "bearing_holder",
    "bored_block",
    "pocketed_plate",
    "polygon_pockets",
    "sensor_housing",
    "Part",
    "Scene",
    "add_noise",
    "combine",
    "compact",
    "random_rotation",
    "transform",
    "weld",
    "box",
    "bent_pipe",
    "capsule",
    "closed_cylinder",
    "cone",
    "cylinder",
    "disk",
    "icosphere",
    "open_cylinder",
    "plane_sheet",
    "sphere_cap",
    "torus",
    "tube",
    "uv_sphere",
    "arc_cylinder",
    "chamfered_cylinder",
    "countersunk_plate",
    "demo_figure",
    "filleted_block",
    "filleted_cylinder",
    "half_bumpy_sphere",
    "plate_with_holes",
    "pocket_grid",
    "rounded_plate",
    "scan",
    "terrain",
]
