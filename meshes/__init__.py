"""Committed gmsh meshes of the half ASTM D1708 micro-tensile specimen.

`meshes.dogbone` holds the parametric gmsh script (all-hexahedral, Hex8, coordinates in
metres) and the loaders `mesh_path` / `load_mesh`; see `meshes/README.md`.
"""
