"""The paper's voting steps: face normals, the grid of cubes, dense and sparse votes, and their peaks."""
