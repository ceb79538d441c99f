"""Specimens, their boundary conditions and what is measured on them.

Dog-bone (paper §2.4, Fig. 1): the mesh is the half width (y >= 0) with a symmetry plane at
y = 0, one end clamped as a grip and the other pulled at the crosshead speed (u_x = delta,
u_y = u_z = 0). Grips, pull, geometry and the width imperfection are also symmetric about the
mid-length plane x = 0 (about the specimen's centre, which stays put while both ends move
apart) and the mid-thickness plane z = t/2, so where the mesh has a node plane at z = t/2
(the coarse and fine meshes) the model solves the quarter x >= 0, z <= t/2 of it: symmetry
planes u_x = 0 on x = 0 and u_z = 0 on z = t/2, the end x = +L/2 pulled by half the
crosshead's travel. Against the whole half-width mesh it gives the same curve on the same
load steps, to Newton's tolerance (tests/acceptance/test_fem_tensile.py), at a quarter of
the cost. The default mesh (three layers, no mid-thickness plane) is solved whole: it made
the bundled reference data, and its diagnosis needs the very runs that made them (an x cut
alone moves the 40 and 60 °C necks' thermal collapse by a load step or two, and the
diagnosis reads those points as structure; docs/fem_tensile.md). Engineering strain =
crosshead travel / 22 mm (the grip separation of data-formats.md §1), engineering stress =
force / initial gauge section.

Prismatic bar (for the verification tests): the same pull on a bar with no fillets, but with
roller ends and symmetry planes y = 0 and z = 0, so that the deformation can stay homogeneous
and be compared with the material-point curve; fully clamped ends would make it
non-homogeneous by construction.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from skfem import MeshHex

from meshes.dogbone import GRIP_DISTANCE_MM, DogboneGeometry, load_mesh

MM = 1e-3
GRIP_DISTANCE_M = GRIP_DISTANCE_MM * MM


@dataclass(frozen=True, eq=False)
class Specimen:
    mesh: MeshHex
    fixed_dofs: np.ndarray  # all Dirichlet dofs
    pulled_dofs: np.ndarray  # the subset moving with the crosshead (u_x = delta)
    travel_per_strain_m: float  # engineering strain = delta / this (delta: the pulled end's)
    section_m2: float  # initial cross-section of the gauge, whole specimen [m2]
    symmetry_factor: float  # whole-specimen force = factor * model force
    centre_faces: np.ndarray  # (n, 4) node indices of the faces on x = 0 (the gauge centre)
    gauge_elements: np.ndarray  # elements of the narrow section (for the gauge temperature)
    crosshead_share: float = 1.0  # the pulled end's speed over the crosshead's
    # planes (axis, coordinate [m]) the model is mirrored through to the whole specimen
    mirror_planes: tuple[tuple[int, float], ...] = ()

    def centre_area(self, x: np.ndarray) -> float:
        """Current area of the model's x = 0 section [m2], projected on the y-z plane."""
        y, z = x[1][self.centre_faces], x[2][self.centre_faces]
        # shoelace on each quad face
        area = 0.5 * np.abs(np.sum(y * np.roll(z, -1, axis=1) - np.roll(y, -1, axis=1) * z,
                                   axis=1))
        return float(area.sum())


def _dofs(nodes: np.ndarray, components: tuple[int, ...]) -> np.ndarray:
    return np.concatenate([3 * nodes + c for c in components])


def _centre_faces(mesh: MeshHex) -> np.ndarray:
    on_plane = np.isclose(mesh.p[0], 0.0, atol=1e-9)
    faces = mesh.facets.T[np.all(on_plane[mesh.facets.T], axis=1)]
    if len(faces) == 0:
        raise ValueError("mesh has no node plane at x = 0 for the gauge-centre measurement")
    # order each face's nodes around its perimeter for the shoelace formula
    out = []
    for f in faces:
        yz = mesh.p[1:, f]
        angle = np.arctan2(yz[1] - yz[1].mean(), yz[0] - yz[0].mean())
        out.append(f[np.argsort(angle)])
    return np.array(out)


def _mirror_symmetric(p: np.ndarray, axis: int, plane: float) -> bool:
    """Whether the node cloud p (3, n) maps onto itself reflected through the plane."""
    scale = np.ptp(p, axis=1).max()
    q = p.copy()
    q[axis] = 2.0 * plane - q[axis]
    key = np.round(p.T / (1e-9 * scale)).astype(np.int64)
    key_q = np.round(q.T / (1e-9 * scale)).astype(np.int64)
    return bool(np.array_equal(np.unique(key, axis=0), np.unique(key_q, axis=0)))


def _keep_elements(mesh: MeshHex, keep: np.ndarray) -> tuple[MeshHex, np.ndarray]:
    """The mesh of the kept elements, its nodes renumbered in their old order; and the old
    node index -> new (-1 for the dropped ones)."""
    t = mesh.t[:, keep]
    used = np.unique(t)
    index = np.full(mesh.p.shape[1], -1)
    index[used] = np.arange(used.size)
    return (MeshHex(np.ascontiguousarray(mesh.p[:, used]), np.ascontiguousarray(index[t])),
            index)


def dogbone(level: str = "default", thickness_mm: float = 2.0,
            imperfection: float = 2e-3, symmetric_part: bool = True) -> Specimen:
    """The dog-bone's symmetric part where the mesh has one (module docstring), else the
    whole half-width mesh, with a smooth width imperfection in the gauge;
    symmetric_part=False: the whole half-width mesh, one end clamped and the other pulled by
    the crosshead's whole travel (what the part is checked against).

    A perfect specimen reaches its load maximum as a bifurcation: Newton must pick the necked
    branch by itself and needs steps 100x smaller there. A width reduction of `imperfection`
    (0.2 % by default) at x = 0, fading as cos^2 to zero at the gauge ends, triggers the neck
    at the centre (where it is measured) and changes the initial section by only that much.
    """
    mesh = load_mesh(level, thickness_mm)
    geom = DogboneGeometry(thickness=thickness_mm)
    half_gauge = 0.5 * geom.narrow_length * MM
    x = mesh.p[0]
    shape = np.where(np.abs(x) < half_gauge, np.cos(0.5 * np.pi * x / half_gauge) ** 2, 0.0)
    p = mesh.p.copy()
    p[1] *= 1.0 - imperfection * shape
    b = mesh.boundaries
    ends = {name: np.unique(mesh.facets[:, b[name]]) for name in ("clamped", "pulled")}
    y_sym = np.unique(mesh.facets[:, b["symmetry"]])
    section = geom.narrow_width * MM * thickness_mm * MM
    mid_z = 0.5 * thickness_mm * MM
    if not (symmetric_part and np.isclose(p[2], mid_z, rtol=0.0, atol=1e-9).any()):
        whole = MeshHex(p, mesh.t)
        fixed = np.unique(np.concatenate([_dofs(ends["clamped"], (0, 1, 2)),
                                          _dofs(ends["pulled"], (0, 1, 2)), _dofs(y_sym, (1,))]))
        return Specimen(whole, fixed, _dofs(ends["pulled"], (0,)), GRIP_DISTANCE_M, section,
                        2.0, _centre_faces(whole), _gauge(whole, half_gauge), 1.0, ((1, 0.0),))
    return _symmetric_part(level, MeshHex(p, mesh.t), ends["pulled"], y_sym, section, mid_z,
                           half_gauge)


def _gauge(mesh: MeshHex, half_gauge_m: float) -> np.ndarray:
    """The elements of the narrow section."""
    return np.flatnonzero(np.abs(mesh.p[:, mesh.t].mean(axis=1)[0]) <= half_gauge_m)


def _symmetric_part(level: str, mesh: MeshHex, pulled: np.ndarray, y_sym: np.ndarray,
                    section_m2: float, mid_z: float, half_gauge_m: float) -> Specimen:
    """The quarter x >= 0, z <= t/2 of the half-width mesh (pulled and y_sym: its nodes at
    the pulled end and on y = 0), with its symmetry planes."""
    for axis, plane in ((0, 0.0), (2, mid_z)):
        if not _mirror_symmetric(mesh.p, axis, plane):
            raise ValueError(f"the {level} dog-bone mesh is not mirror symmetric about "
                             f"{'xyz'[axis]} = {plane * 1e3:g} mm")
    centres = mesh.p[:, mesh.t].mean(axis=1)
    part, index = _keep_elements(mesh, (centres[0] > 0.0) & (centres[2] < mid_z))
    pulled, y_sym = index[pulled], index[y_sym]
    pulled, y_sym = pulled[pulled >= 0], y_sym[y_sym >= 0]  # -1: a node of the cut-off part

    def on(axis: int, value: float) -> np.ndarray:
        return np.flatnonzero(np.isclose(part.p[axis], value, rtol=0.0, atol=1e-9))

    fixed = np.unique(np.concatenate([_dofs(pulled, (0, 1, 2)), _dofs(y_sym, (1,)),
                                      _dofs(on(0, 0.0), (0,)), _dofs(on(2, mid_z), (2,))]))
    share = 0.5  # each end moves half the crosshead's travel away from the fixed centre
    # the fields show the whole specimen: mirrored through the cuts and the mesh's own y = 0
    planes = ((0, 0.0), (2, mid_z), (1, 0.0))
    return Specimen(part, fixed, _dofs(pulled, (0,)), share * GRIP_DISTANCE_M, section_m2,
                    4.0, _centre_faces(part), _gauge(part, half_gauge_m), share, planes)


def prismatic_bar(length_mm: float = 22.0, width_mm: float = 4.8, thickness_mm: float = 2.0,
                  n_length: int = 16, n_width: int = 3, n_thickness: int = 2) -> Specimen:
    """A quarter bar (symmetry planes y = 0, z = 0) from x = -L/2 to L/2 with roller ends."""
    mesh = MeshHex.init_tensor(
        np.linspace(-0.5 * length_mm, 0.5 * length_mm, 2 * (n_length // 2) + 1) * MM,
        np.linspace(0.0, 0.5 * width_mm, n_width + 1) * MM,
        np.linspace(0.0, 0.5 * thickness_mm, n_thickness + 1) * MM)
    x, y, z = mesh.p
    left = np.flatnonzero(np.isclose(x, x.min()))
    right = np.flatnonzero(np.isclose(x, x.max()))
    fixed = np.unique(np.concatenate([
        _dofs(left, (0,)), _dofs(right, (0,)),
        _dofs(np.flatnonzero(np.isclose(y, 0.0)), (1,)),
        _dofs(np.flatnonzero(np.isclose(z, 0.0)), (2,))]))
    return Specimen(mesh, fixed, _dofs(right, (0,)), length_mm * MM,
                    width_mm * thickness_mm * MM * MM, 4.0, _centre_faces(mesh),
                    np.arange(mesh.t.shape[1]), 1.0, ((1, 0.0), (2, 0.0)))


def mirror_to_whole(spec: Specimen, x: np.ndarray, node_values: dict[str, np.ndarray],
                    cell_values: dict[str, np.ndarray]
                    ) -> tuple[np.ndarray, np.ndarray, dict, dict]:
    """The model's fields reflected through its symmetry planes onto the whole specimen:
    points x (n, 3) [m], cells (m, 8), the node and cell values. Vectors among the node
    values (shape (n, 3)) change the sign of their component normal to each plane; nodes on
    a plane are shared, and a reflected hexahedron's nodes are renumbered as if its first
    local coordinate ran the other way, so that it keeps the sense (the sign of the Jacobian)
    of the element it mirrors."""
    points, cells = x.copy(), spec.mesh.t.T.copy()
    nodes, elems = dict(node_values), dict(cell_values)
    # skfem's local nodes (0,0,0), (0,0,1), (0,1,0), (1,0,0), (0,1,1), (1,0,1), (1,1,0),
    # (1,1,1) with the first coordinate reversed: a reflection reverses the element's sense
    swap = np.array([3, 5, 6, 0, 7, 1, 2, 4])
    for axis, plane in spec.mirror_planes:
        on_plane = np.isclose(points[:, axis], plane, rtol=0.0, atol=1e-9)
        index = np.arange(len(points))
        index[~on_plane] = len(points) + np.arange(np.count_nonzero(~on_plane))
        reflected = points[~on_plane].copy()
        reflected[:, axis] = 2.0 * plane - reflected[:, axis]
        points = np.concatenate([points, reflected])
        for key, value in nodes.items():
            extra = value[~on_plane].copy()
            if value.ndim == 2 and value.shape[1] == 3:
                extra[:, axis] *= -1.0
            nodes[key] = np.concatenate([value, extra])
        cells = np.concatenate([cells, index[cells][:, swap]])
        elems = {key: np.concatenate([value, value]) for key, value in elems.items()}
    return points, cells, nodes, elems
