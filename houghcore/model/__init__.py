"""The simplified model: primitives and their text form, boundary loops, charts, tessellation,
substitution, and the decoder that rebuilds a mesh from a simplified file."""
