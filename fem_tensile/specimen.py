"""Specimens, their boundary conditions and what is measured on them.

Dog-bone (paper §2.4, Fig. 1): half the width (y >= 0) with a symmetry plane at y = 0, the end
face x = -L/2 clamped (all components fixed, as a grip), the end face x = +L/2 pulled at the
crosshead speed (u_x = delta, u_y = u_z = 0). Engineering strain = delta / 22 mm (the grip
separation of data-format §1), engineering stress = force / initial gauge section.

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
    gauge_length_m: float  # engineering strain = delta / gauge_length
    section_m2: float  # initial cross-section of the gauge, whole specimen [m2]
    symmetry_factor: float  # whole-specimen force = factor * model force
    centre_faces: np.ndarray  # (n, 4) node indices of the faces on x = 0 (the gauge centre)
    gauge_elements: np.ndarray  # elements of the narrow section (for the gauge temperature)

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


def dogbone(level: str = "default", thickness_mm: float = 2.0,
            imperfection: float = 2e-3) -> Specimen:
    """The half dog-bone with a smooth width imperfection in the gauge.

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
    mesh = MeshHex(p, mesh.t, _boundaries=mesh.boundaries, _subdomains=mesh.subdomains)
    b = mesh.boundaries
    clamped = np.unique(mesh.facets[:, b["clamped"]])
    pulled = np.unique(mesh.facets[:, b["pulled"]])
    symmetry = np.unique(mesh.facets[:, b["symmetry"]])
    fixed = np.unique(np.concatenate([_dofs(clamped, (0, 1, 2)), _dofs(pulled, (0, 1, 2)),
                                      _dofs(symmetry, (1,))]))
    centres = mesh.p[:, mesh.t].mean(axis=1)
    gauge = np.flatnonzero(np.abs(centres[0]) <= 0.5 * geom.narrow_length * MM)
    return Specimen(mesh, fixed, _dofs(pulled, (0,)), GRIP_DISTANCE_M,
                    geom.narrow_width * MM * thickness_mm * MM, 2.0, _centre_faces(mesh), gauge)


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
                    np.arange(mesh.t.shape[1]))
