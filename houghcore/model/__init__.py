"""The simplified model: the primitives' text form, boundary loops, charts, tessellation,
substitution, and the decoder that rebuilds a mesh from a simplified file (the primitive
records themselves are their kinds', :mod:`houghcore.kinds`)."""
