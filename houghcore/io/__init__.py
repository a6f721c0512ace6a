"""Reading and writing: one reader module per format, the simplified OBJ writer, the sidecar, and
the exact size of a simplified file."""
