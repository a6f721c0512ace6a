"""The command line: argument parsing, batch runs over many meshes, progress on stderr."""
