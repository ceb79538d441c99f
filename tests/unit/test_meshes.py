"""Checks of the half ASTM D1708 dog-bone hex meshes (meshes/dogbone.py).

Coordinates are in metres; geometry parameters in mm.
"""

import numpy as np
import pytest

import meshes.dogbone as dogbone
from meshes.dogbone import LEVELS, MM, DogboneGeometry

GEOM = DogboneGeometry()
MIN_ACROSS = {"coarse": 4, "default": 6, "fine": 8}  # gauge elements across the half width

# 2x2x2 Gauss rule on skfem's reference hex [0, 1]^3: exact for the trilinear det J
_G = 0.5 + np.array([-1.0, 1.0]) / (2.0 * np.sqrt(3.0))
GAUSS = np.array(np.meshgrid(_G, _G, _G, indexing="ij")).reshape(3, -1)
CORNERS = np.array(np.meshgrid([0.0, 1.0], [0.0, 1.0], [0.0, 1.0], indexing="ij")).reshape(3, -1)


def jacobians(mesh, X: np.ndarray) -> np.ndarray:
    """det J at reference points X, signed so that a well-oriented hex is positive.

    skfem's hex reference element is point-reflected with respect to MeshHex's corner order
    (``MeshHex()`` itself, the unit cube, has det J = -1), so the raw sign is normalised by
    that of the unit cube: an inverted element shows up as a sign change.
    """
    from skfem import MeshHex

    ref = np.sign(MeshHex().mapping().detDF(np.full((3, 1), 0.5))).item()
    return ref * mesh.mapping().detDF(X)


def scaled_jacobians(mesh) -> np.ndarray:
    """Per element, the minimum over the 8 corners of det(unit edge vectors), 1 = cube."""
    from skfem import MeshHex

    ref = MeshHex().p  # unit-cube corners in MeshHex's local order (its t is 0..7)
    corners = []
    for c in range(8):
        edges = []
        for ax in range(3):
            # the corner's neighbour along reference axis `ax`, edge oriented along +ax
            n = next(
                j
                for j in range(8)
                if np.sum(ref[:, j] != ref[:, c]) == 1 and ref[ax, j] != ref[ax, c]
            )
            v = (ref[ax, n] - ref[ax, c]) * (mesh.p[:, mesh.t[n]] - mesh.p[:, mesh.t[c]])
            edges.append(v / np.linalg.norm(v, axis=0))
        corners.append(np.einsum("ij,ij->j", np.cross(edges[0], edges[1], axis=0), edges[2]))
    return np.min(corners, axis=0)


def element_volumes(mesh) -> np.ndarray:
    """Exact volume of every (trilinear) hex, m^3."""
    return jacobians(mesh, GAUSS).sum(axis=1) / GAUSS.shape[1]


def chord_excess_mm2(mesh, geom: DogboneGeometry) -> float:
    """Area the straight-edged arcs add to the true fillets (chords lie inside the circle,
    i.e. on the material side of the concave fillet), summed over both ends, mm^2."""
    a, R = 0.5 * geom.narrow_length, geom.fillet_radius
    p = mesh.p[:, np.isclose(mesh.p[2], 0.0)] / MM
    total = 0.0
    for s in (-1.0, 1.0):
        dx, dy = s * (p[0] - s * a), p[1] - (0.5 * geom.narrow_width + R)
        on_arc = np.isclose(np.hypot(dx, dy), R, rtol=1e-9) & (dx >= -1e-9) & (dy <= 1e-9)
        theta = np.sort(np.arctan2(dy[on_arc], dx[on_arc]))
        assert np.isclose(theta[0], -0.5 * np.pi) and np.isclose(theta[-1], 0.0)
        d = np.diff(theta)
        total += 0.5 * R**2 * float(np.sum(d - np.sin(d)))
    return total


def check_mesh(mesh, geom: DogboneGeometry, min_sj: float = 0.5) -> None:
    """Named boundaries on the right planes, positive Jacobians, volume."""
    X, t = 0.5 * geom.overall_length * MM, geom.thickness * MM
    planes = {"symmetry": (1, 0.0), "clamped": (0, -X), "pulled": (0, X)}
    boundary = set(mesh.boundary_facets().tolist())
    for name, (axis, value) in planes.items():
        facets = mesh.boundaries[name]
        assert len(facets) > 0, name
        assert set(facets.tolist()) <= boundary, f"{name}: interior facets"
        coord = mesh.p[axis][mesh.facets[:, facets]]
        np.testing.assert_allclose(coord, value, atol=1e-12 * X, err_msg=name)
        # complete: every boundary facet on that plane is in the set
        on_plane = np.all(np.isclose(mesh.p[axis][mesh.facets], value, atol=1e-12 * X), axis=0)
        assert set(np.flatnonzero(on_plane).tolist()) & boundary == set(facets.tolist()), name
    assert set(mesh.subdomains) == {"specimen"}
    assert len(mesh.subdomains["specimen"]) == mesh.nelements

    # corners + Gauss points: a trilinear hex with det J > 0 at its 8 corners is valid
    detJ = jacobians(mesh, np.hstack([CORNERS, GAUSS]))
    assert np.all(detJ > 0.0), "inverted or degenerate hexahedron"
    # no badly distorted element either; the worst corner is where the block cut meets the
    # end face (45 degrees, sin 45 = 0.707, for the standard fillet; ~0.57 for R = 4 mm)
    assert np.min(scaled_jacobians(mesh)) > min_sj

    np.testing.assert_allclose(mesh.p.min(axis=1), [-X, 0.0, 0.0], atol=1e-15)
    np.testing.assert_allclose(mesh.p.max(axis=1), [X, 0.5 * geom.end_width * MM, t], rtol=1e-12)

    volume = element_volumes(mesh).sum()
    exact = geom.half_volume_m3()
    # straight edges approximate the circular fillets: they only ADD material, and by
    # exactly the chord segments, so the mesh volume is checked tightly against that
    polygonal = (geom.half_area_mm2() + chord_excess_mm2(mesh, geom)) * geom.thickness * MM**3
    np.testing.assert_allclose(volume, polygonal, rtol=1e-10)
    assert exact < volume < exact * (1.0 + 1e-3)


@pytest.fixture(scope="module", params=list(LEVELS))
def committed(request):
    level = request.param
    return level, dogbone.load_mesh(level)


def test_committed_mesh(committed):
    level, mesh = committed
    assert mesh.__class__.__name__ == "MeshHex1"
    assert mesh.nelements == LEVELS[level].n_hex(), "committed file stale: regenerate it"
    check_mesh(mesh, GEOM, min_sj=0.7)


def test_gauge_finer_than_tabs(committed):
    level, mesh = committed
    a, R = 0.5 * GEOM.narrow_length * MM, GEOM.fillet_radius * MM
    x = mesh.p[0][mesh.t].mean(axis=0)
    vol = element_volumes(mesh)
    gauge, tab = vol[np.abs(x) < a], vol[np.abs(x) > a + R]
    # every tab element is larger than every gauge element, and >2x larger on average
    assert tab.min() > gauge.max()
    assert tab.mean() > 2.0 * gauge.mean() and np.median(tab) > 2.0 * np.median(gauge)
    # elements across the gauge half width: node rows on the mid cross-section x = 0
    mid = np.isclose(mesh.p[0], 0.0, atol=1e-12) & np.isclose(mesh.p[2], 0.0)
    n_across = len(np.unique(np.round(mesh.p[1][mid], 12))) - 1
    assert n_across == LEVELS[level].n_width >= MIN_ACROSS[level]


def test_levels_are_nested_in_size():
    counts = [LEVELS[k].n_hex() for k in ("coarse", "default", "fine")]
    assert 1000 <= counts[0] <= 2000 and 4000 <= counts[1] <= 8000
    assert 2.0 <= counts[2] / counts[1] <= 3.0


def test_skfem_plain_load_gives_named_boundaries():
    from skfem import MeshHex

    mesh = MeshHex.load(str(dogbone.mesh_path("coarse")), ignore_orientation=True)
    assert {"symmetry", "clamped", "pulled"} <= set(mesh.boundaries)


def test_committed_paths_and_sizes():
    for level in LEVELS:
        path = dogbone.mesh_path(level)
        assert path == dogbone.MESH_DIR / f"dogbone_half_{level}_t2.0.msh"
        assert path.stat().st_size < 3 * 2**20


@pytest.mark.parametrize(
    "call", [dogbone.mesh_path, dogbone.load_mesh, dogbone.build_mesh, dogbone.mesh_filename]
)
def test_unknown_level(call):
    with pytest.raises(ValueError, match="coarse, default, fine"):
        call("medium")


def test_geometry_validation():
    assert GEOM.tab_length == pytest.approx(2.375)
    assert GEOM.shoulder_height == pytest.approx(0.0, abs=1e-12)
    with pytest.raises(ValueError, match="overshoot"):
        DogboneGeometry(fillet_radius=6.0)
    with pytest.raises(ValueError, match="no straight tab"):
        DogboneGeometry(end_width=30.0, fillet_radius=8.0)
    with pytest.raises(ValueError):
        DogboneGeometry(thickness=0.0)
    assert dogbone.mesh_filename("fine", DogboneGeometry(thickness=2.25)).endswith("t2.25.msh")
    assert dogbone.mesh_filename("fine", DogboneGeometry(fillet_radius=5.0)) != (
        dogbone.mesh_filename("fine")
    )


def test_thickness_3mm(tmp_path):
    geom = DogboneGeometry(thickness=3.0)
    path = dogbone.build_mesh("coarse", geom, tmp_path / "t3.msh")
    mesh = dogbone.read_mesh(path)
    assert np.ptp(mesh.p[2]) == pytest.approx(3e-3, rel=1e-12)
    check_mesh(mesh, geom)


def test_smaller_fillet_with_shoulder(tmp_path):
    geom = DogboneGeometry(fillet_radius=4.0)  # 1.55 mm straight shoulder at each end
    mesh = dogbone.read_mesh(dogbone.build_mesh("coarse", geom, tmp_path / "r4.msh"))
    assert mesh.nelements == LEVELS["coarse"].n_hex()
    check_mesh(mesh, geom)


def test_gmsh_session_left_clean(tmp_path):
    import gmsh

    dogbone.build_mesh("coarse", path=tmp_path / "a.msh")
    assert not gmsh.isInitialized()
    # a caller's own session survives, with its options restored
    gmsh.initialize(readConfigFiles=False, interruptible=False)
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        gmsh.option.setNumber("Mesh.ScalingFactor", 1.0)
        gmsh.model.add("caller")
        dogbone.build_mesh("coarse", path=tmp_path / "b.msh")
        assert gmsh.isInitialized() and gmsh.model.getCurrent() == "caller"
        assert gmsh.option.getNumber("Mesh.ScalingFactor") == 1.0
    finally:
        gmsh.finalize()
    assert (tmp_path / "a.msh").read_bytes() == (tmp_path / "b.msh").read_bytes()


def test_command_line(tmp_path, capsys):
    dogbone.main(["--level", "coarse", "--thickness-mm", "2.5", "--output-dir", str(tmp_path)])
    assert (tmp_path / "dogbone_half_coarse_t2.5.msh").exists()
    assert "coarse" in capsys.readouterr().out
