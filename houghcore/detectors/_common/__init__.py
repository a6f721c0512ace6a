"""What the detectors share, whatever their kind: face assignment (:mod:`.assign`), the axis
Hough of face pairs and the cubes pairs are drawn in (:mod:`.axis_hough`), the 2-D circle and
line Hough across an axis (:mod:`.hough2d`), the angular span of faces about an axis
(:mod:`.arc`), the least-squares sphere the sphere step refits and the other kinds' gates
compare with (:mod:`.sphere_fit`), and the least-squares plane and outline the plane step and the
plane kind share (:mod:`.plane_fit`), and a finder run on the sub-mesh of the faces still in
the mesh (:mod:`.active`)."""
