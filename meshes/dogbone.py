"""Parametric all-hexahedral gmsh mesh of the half ASTM D1708 micro-tensile dog-bone.

Model (paper §2.4, Fig. 1: half specimen, symmetry BC on the cut plane, one end clamped,
constant speed on the other, finer mesh in the central part, hexahedral elements). The
decision taken for ionoheal is a LONGITUDINAL cut:

* the full specimen length is modelled, cut by the symmetry plane through the width,
  y = 0, so the mesh is the half width y >= 0;
* x is the pulling direction, -L/2 <= x <= +L/2; z runs through the thickness,
  0 <= z <= thickness (the full thickness is meshed: no symmetry is assumed in z);
* physical groups the FE code relies on: ``specimen`` (the volume), ``symmetry`` (face
  y = 0, u_y = 0), ``clamped`` (end face x = -L/2) and ``pulled`` (end face x = +L/2,
  prescribed constant speed);
* the geometry is defined in mm (`DogboneGeometry`) but the mesh file is written in
  METRES (gmsh ``Mesh.ScalingFactor = 1e-3``), like everything inside ionoheal.

Planform (half width): narrow section |x| <= l/2, 0 <= y <= w/2; at each end a concave
quarter-circle fillet of radius R, centred at (±l/2, w/2 + R), joins the narrow edge
tangentially and ends at x = ±(l/2 + R) with a vertical tangent; a straight tab at the full
end width W follows up to x = ±L/2. Default R = (W - w)/2 = 5.55 mm: the quarter circle
then reaches exactly the end width, inside the (L - l)/2 = 7.925 mm available per end, and
leaves a 2.375 mm straight tab. ASTM D1708 does not fix R in the commonly quoted figures
(validation.md §E). A smaller R is accepted: a straight shoulder x = ±(l/2 + R) then rises
from y = w/2 + R to W/2. A larger R (arc shorter than a quarter) is rejected.

Elements: Hex8 only, so fem_tensile can use skfem.MeshHex with an F-bar/B-bar treatment.
The planform is meshed with structured (transfinite, recombined) quad blocks and extruded
through the thickness in ``n_layers`` recombined layers:

* gauge: one rectangular block, ``n_gauge`` x ``n_width`` quads (the finest elements);
* each end: the fillet + tab pentagon is cut by the straight segment from the tab's outer
  corner (±L/2, 0) to the arc point at 45 degrees, giving two 4-sided blocks whose corners
  are all ~90 degrees except ~45 degrees at (±L/2, 0); any other cut of that pentagon into
  two blocks puts a ~0 degree corner where the arc is tangent to a straight side.

Run ``python -m meshes.dogbone --level all`` to regenerate the committed files.
"""

from __future__ import annotations

import argparse
import hashlib
import math
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from dataclasses import asdict, dataclass, fields, replace
from pathlib import Path

import gmsh
import numpy as np

from material.fileio import atomic_path

MESH_DIR = Path(__file__).resolve().parent
MM = 1.0e-3  # m per mm: the .msh coordinates are in metres
BOUNDARY_NAMES = ("symmetry", "clamped", "pulled")
VOLUME_NAME = "specimen"

_GMSH_HEX8 = 5
_GMSH_QUAD4 = 3
_TOL_MM = 1.0e-9  # geometric comparisons in mm
# The grips' separation (ASTM D1708: 22 mm): the FE model pulls the specimen over it, and the
# test programme's strain rate is crosshead speed / 22 mm (docs/data-formats.md §1).
GRIP_DISTANCE_MM = 22.0


@dataclass(frozen=True)
class DogboneGeometry:
    """ASTM D1708 micro-tensile specimen, all lengths in mm (full widths, not halves).

    overall_length L, narrow_length l (gauge), narrow_width w, end_width W, thickness t,
    fillet_radius R (quarter circle tangent to the narrow section, see module docstring).
    """

    overall_length: float = 38.1
    narrow_length: float = 22.25
    narrow_width: float = 4.8
    end_width: float = 15.9
    thickness: float = 2.0
    fillet_radius: float = 5.55

    def __post_init__(self) -> None:
        for f in fields(self):
            if not getattr(self, f.name) > 0.0:
                raise ValueError(f"{f.name} must be > 0 mm, got {getattr(self, f.name)!r}")
        if self.narrow_width >= self.end_width:
            raise ValueError("narrow_width must be smaller than end_width")
        if self.narrow_length >= self.overall_length:
            raise ValueError("narrow_length must be smaller than overall_length")
        step = 0.5 * (self.end_width - self.narrow_width)
        if self.fillet_radius > step + _TOL_MM:
            raise ValueError(
                f"fillet_radius {self.fillet_radius} mm > (end_width - narrow_width)/2 = "
                f"{step} mm: a tangent quarter circle would overshoot the end width"
            )
        if self.fillet_radius >= 0.5 * (self.overall_length - self.narrow_length) - _TOL_MM:
            raise ValueError("fillet_radius leaves no straight tab: R >= (L - l)/2")

    @property
    def tab_length(self) -> float:
        """Length of the straight full-width tab at each end, mm."""
        return 0.5 * (self.overall_length - self.narrow_length) - self.fillet_radius

    @property
    def shoulder_height(self) -> float:
        """Straight shoulder between the fillet end and the end width, mm (0 by default)."""
        return max(0.0, 0.5 * (self.end_width - self.narrow_width) - self.fillet_radius)

    def half_area_mm2(self) -> float:
        """Exact planform area of the half width (y >= 0), mm^2 (true circular fillets)."""
        a, h = 0.5 * self.narrow_length, 0.5 * self.narrow_width
        H, R = 0.5 * self.end_width, self.fillet_radius
        fillet = R * (h + R) - 0.25 * math.pi * R**2  # under the arc, l/2 <= |x| <= l/2 + R
        return 2.0 * a * h + 2.0 * (fillet + self.tab_length * H)

    def half_volume_m3(self) -> float:
        """Exact volume of the half specimen, m^3."""
        return self.half_area_mm2() * self.thickness * MM**3


@dataclass(frozen=True)
class MeshLevel:
    """Structured element counts of one refinement level.

    n_width: elements across the gauge half width (also along the block cuts and the tab
    top edge); n_gauge: along the gauge length; n_fillet: along the first (gauge-side) half
    of each arc and the tab bottom edge; n_tab: along the second half of each arc (plus
    shoulder) and the end face; n_layers: through the thickness.
    """

    n_width: int
    n_gauge: int
    n_fillet: int
    n_tab: int
    n_layers: int

    def n_hex(self) -> int:
        """Number of Hex8 elements."""
        per_layer = self.n_gauge * self.n_width + 2 * self.n_width * (self.n_fillet + self.n_tab)
        return per_layer * self.n_layers


# Gauge elements nearly square in x-y (dx/dy = 1.07-1.18); every tab element is larger than
# every gauge element, >2x on average (checked in tests/test_meshes.py).
LEVELS: dict[str, MeshLevel] = {
    "coarse": MeshLevel(n_width=6, n_gauge=52, n_fillet=10, n_tab=8, n_layers=2),
    "default": MeshLevel(n_width=10, n_gauge=80, n_fillet=18, n_tab=14, n_layers=3),
    "fine": MeshLevel(n_width=14, n_gauge=110, n_fillet=24, n_tab=18, n_layers=4),
}


def _level_spec(level: str) -> MeshLevel:
    try:
        return LEVELS[level]
    except KeyError:
        raise ValueError(
            f"unknown mesh level {level!r}; allowed levels: {', '.join(LEVELS)}"
        ) from None


def _thickness_tag(thickness_mm: float) -> str:
    # "2.0" as in the committed names, but never round 2.25 onto 2.2
    if round(thickness_mm, 1) == thickness_mm:
        return f"{thickness_mm:.1f}"
    return f"{thickness_mm:g}"


def mesh_filename(level: str, geometry: DogboneGeometry = DogboneGeometry()) -> str:
    """File name for a level and geometry, e.g. ``dogbone_half_default_t2.0.msh``.

    Geometries that differ from the standard one in more than the thickness get a short
    hash suffix so they can never overwrite a committed file.
    """
    _level_spec(level)
    name = f"dogbone_half_{level}_t{_thickness_tag(geometry.thickness)}"
    if replace(geometry, thickness=DogboneGeometry.thickness) != DogboneGeometry():
        digest = hashlib.sha1(repr(sorted(asdict(geometry).items())).encode()).hexdigest()
        name += f"_{digest[:8]}"
    return name + ".msh"


@contextmanager
def _gmsh_session(options: dict[str, float]) -> Iterator[None]:
    """Initialise gmsh (unless the caller already did), silence it, set `options`.

    Everything is restored/finalised on exit so a caller's own gmsh session is untouched.
    """
    own = not gmsh.isInitialized()
    if own:
        # interruptible=False: no SIGINT handler, so this also works off the main thread
        gmsh.initialize(readConfigFiles=False, interruptible=False)
    settings = {"General.Terminal": 0.0, **options}
    old = {k: gmsh.option.getNumber(k) for k in settings}
    try:
        for k, v in settings.items():
            gmsh.option.setNumber(k, v)
        yield
    finally:
        if own:
            gmsh.finalize()
        else:
            for k, v in old.items():
                gmsh.option.setNumber(k, v)


def _add_planform(g: DogboneGeometry, spec: MeshLevel) -> list[int]:
    """Create the recombined transfinite quad blocks of the half planform (z = 0, mm)."""
    geo = gmsh.model.geo
    a, h = 0.5 * g.narrow_length, 0.5 * g.narrow_width
    H, X, R = 0.5 * g.end_width, 0.5 * g.overall_length, g.fillet_radius
    nw = spec.n_width

    def point(x: float, y: float) -> int:
        return geo.addPoint(x, y, 0.0)

    def transfinite(curve: int, n_seg: int) -> int:
        geo.mesh.setTransfiniteCurve(curve, n_seg + 1)
        return curve

    def line(p: int, q: int, n_seg: int) -> int:
        return transfinite(geo.addLine(p, q), n_seg)

    def block(loop: Sequence[int], corners: Sequence[int], ccw: bool) -> int:
        # loops are written counter-clockwise for the +x end; mirror reverses them
        curves = list(loop) if ccw else [-c for c in reversed(loop)]
        surf = geo.addPlaneSurface([geo.addCurveLoop(curves)])
        geo.mesh.setTransfiniteSurface(surf, cornerTags=list(corners))
        geo.mesh.setRecombine(2, surf)
        return surf

    g0 = {s: point(s * a, 0.0) for s in (-1, 1)}  # gauge corners on the symmetry plane
    g1 = {s: point(s * a, h) for s in (-1, 1)}  # fillet start (tangent point)
    side = {s: line(g1[s], g0[s], nw) for s in (-1, 1)}  # gauge / fillet interface
    bottom = line(g0[-1], g0[1], spec.n_gauge)
    top = line(g1[1], g1[-1], spec.n_gauge)
    surfaces = [block([bottom, -side[1], top, side[-1]], [g0[-1], g0[1], g1[1], g1[-1]], True)]

    c45 = math.cos(0.25 * math.pi)
    for s in (-1, 1):
        centre = point(s * a, h + R)
        mid = point(s * (a + R * c45), h + R - R * c45)  # arc point at 45 degrees
        arc_end = point(s * (a + R), h + R)  # vertical tangent
        e0 = point(s * X, 0.0)
        e1 = point(s * X, H)
        # block A: gauge side, under the first half of the arc
        tab_bottom = line(g0[s], e0, spec.n_fillet)
        cut = line(e0, mid, nw)
        arc1 = transfinite(geo.addCircleArc(mid, centre, g1[s]), spec.n_fillet)
        surfaces.append(block([tab_bottom, cut, arc1, side[s]], [g0[s], e0, mid, g1[s]], s > 0))
        # block B: tab, under the second half of the arc (+ optional straight shoulder)
        if g.shoulder_height > _TOL_MM:
            corner = point(s * (a + R), H)
            arc_len = 0.25 * math.pi * R
            n_sh = max(1, round(spec.n_tab * g.shoulder_height / (g.shoulder_height + arc_len)))
            n_arc = max(1, spec.n_tab - n_sh)
            inner = [line(corner, arc_end, n_sh)]
        else:
            corner, n_sh, n_arc, inner = arc_end, 0, spec.n_tab, []
        arc2 = transfinite(geo.addCircleArc(arc_end, centre, mid), n_arc)
        end_face = line(e0, e1, n_sh + n_arc)
        tab_top = line(e1, corner, nw)
        surfaces.append(
            block([end_face, tab_top, *inner, arc2, -cut], [e0, e1, corner, mid], s > 0)
        )
    return surfaces


def _surfaces_in_box(xmin: float, ymin: float, xmax: float, ymax: float, zmax: float) -> list:
    eps = 1.0e-6
    ents = gmsh.model.getEntitiesInBoundingBox(
        xmin - eps, ymin - eps, -eps, xmax + eps, ymax + eps, zmax + eps, dim=2
    )
    return [tag for _, tag in ents]


def _build_model(g: DogboneGeometry, spec: MeshLevel) -> None:
    surfaces = _add_planform(g, spec)
    gmsh.model.geo.extrude(
        [(2, s) for s in surfaces],
        0.0,
        0.0,
        g.thickness,
        numElements=[spec.n_layers],
        recombine=True,
    )
    gmsh.model.geo.synchronize()
    X, H, t = 0.5 * g.overall_length, 0.5 * g.end_width, g.thickness
    groups = {
        "symmetry": _surfaces_in_box(-X, 0.0, X, 0.0, t),
        "clamped": _surfaces_in_box(-X, 0.0, -X, H, t),
        "pulled": _surfaces_in_box(X, 0.0, X, H, t),
    }
    for name, tags in groups.items():
        if not tags:
            raise RuntimeError(f"no geometric surface found for physical group {name!r}")
        gmsh.model.addPhysicalGroup(2, tags, name=name)
    volumes = [tag for _, tag in gmsh.model.getEntities(3)]
    gmsh.model.addPhysicalGroup(3, volumes, name=VOLUME_NAME)


def _check_mesh(spec: MeshLevel) -> None:
    """Fail the build on any non-hex element or non-positive scaled Jacobian."""
    types, tags, _ = gmsh.model.mesh.getElements(3)
    if list(types) != [_GMSH_HEX8]:
        raise RuntimeError(f"volume mesh is not all Hex8: gmsh element types {list(types)}")
    if len(tags[0]) != spec.n_hex():
        raise RuntimeError(f"{len(tags[0])} hexes generated, {spec.n_hex()} expected")
    min_sj = float(np.min(gmsh.model.mesh.getElementQualities(tags[0], "minSJ")))
    if not min_sj > 0.0:
        raise RuntimeError(f"degenerate or inverted hexahedron: min scaled Jacobian {min_sj}")
    for dim, tag in gmsh.model.getPhysicalGroups(2):
        for entity in gmsh.model.getEntitiesForPhysicalGroup(dim, tag):
            ftypes, _, _ = gmsh.model.mesh.getElements(2, entity)
            if list(ftypes) != [_GMSH_QUAD4]:
                raise RuntimeError(f"boundary surface {entity} is not all Quad4")


def build_mesh(
    level: str = "default",
    geometry: DogboneGeometry = DogboneGeometry(),
    path: Path | None = None,
) -> Path:
    """Mesh the half dog-bone with gmsh and write it as MSH 4.1 (ASCII, coordinates in m).

    level: ``coarse``, ``default`` or ``fine`` (see `LEVELS`); geometry in mm; path: output
    file (default ``MESH_DIR / mesh_filename(level, geometry)``). Only the physical groups
    (``specimen`` hexes and the ``symmetry``/``clamped``/``pulled`` quads) are saved.
    Returns the path written. The file is written atomically (temporary file + rename).
    """
    spec = _level_spec(level)
    path = Path(path) if path is not None else MESH_DIR / mesh_filename(level, geometry)
    path.parent.mkdir(parents=True, exist_ok=True)
    options = {
        "Mesh.MshFileVersion": 4.1,
        "Mesh.Binary": 0,
        "Mesh.SaveAll": 0,
        "Mesh.ScalingFactor": MM,
    }
    with _gmsh_session(options):
        gmsh.model.add(f"dogbone_half_{level}")
        try:
            _build_model(geometry, spec)
            gmsh.model.mesh.generate(3)
            _check_mesh(spec)
            # gmsh picks the format from the extension: the temporary path keeps ".msh"
            with atomic_path(path) as tmp:
                gmsh.write(str(tmp))
        finally:
            gmsh.model.remove()
    return path


def mesh_path(level: str, thickness_mm: float = 2.0) -> Path:
    """Path of the committed mesh of a level and thickness (mm); built if missing."""
    geometry = DogboneGeometry(thickness=thickness_mm)
    path = MESH_DIR / mesh_filename(level, geometry)
    if not path.exists():
        build_mesh(level, geometry, path)
    return path


def read_mesh(path: Path | str):
    """Load a mesh written by `build_mesh` as ``skfem.MeshHex`` (coordinates in m).

    Boundaries come from skfem's own meshio import (the same as ``MeshHex.load(path)``):
    meshio turns the gmsh physical groups into ``cell_sets`` and skfem matches their quads
    to mesh facets, giving ``mesh.boundaries['symmetry'|'clamped'|'pulled']`` and
    ``mesh.subdomains['specimen']``. Differences from a bare ``MeshHex.load``:
    ``file_format="gmsh"`` (otherwise meshio first tries ANSYS for ".msh" and prints an
    empty line), ``ignore_orientation=True`` (skfem 12 cannot orient quad facets: it only
    logs "Failure to orient a boundary." and keeps the same facet indices), and meshio's
    ``gmsh:bounding_entities`` set, which skfem would misread as a subdomain, is dropped.
    """
    import meshio  # deferred: importing skfem/meshio costs ~1 s
    from skfem import MeshHex
    from skfem.io.meshio import from_meshio

    mesh = from_meshio(meshio.read(path, file_format="gmsh"), ignore_orientation=True)
    if not isinstance(mesh, MeshHex):
        raise RuntimeError(f"{path}: expected a Hex8 mesh, got {type(mesh).__name__}")
    boundaries = mesh.boundaries or {}
    missing = [n for n in BOUNDARY_NAMES if len(boundaries.get(n, ())) == 0]
    if missing:
        raise RuntimeError(f"{path}: boundaries {missing} missing after import")
    subdomains = {k: v for k, v in (mesh.subdomains or {}).items() if not k.startswith("gmsh:")}
    return replace(mesh, _subdomains=subdomains or None)


def load_mesh(level: str = "default", thickness_mm: float = 2.0):
    """The half dog-bone as ``skfem.MeshHex`` in metres, with named boundaries.

    ``mesh.boundaries`` holds facet indices for ``symmetry`` (y = 0), ``clamped``
    (x = -L/2) and ``pulled`` (x = +L/2); ``mesh.subdomains['specimen']`` all elements.
    """
    return read_mesh(mesh_path(level, thickness_mm))


def main(argv: Sequence[str] | None = None) -> None:
    """Command line: regenerate the mesh files (``python -m meshes.dogbone``)."""
    parser = argparse.ArgumentParser(
        prog="python -m meshes.dogbone",
        description="Regenerate the half ASTM D1708 dog-bone hex meshes (gmsh, metres).",
    )
    parser.add_argument("--level", choices=[*LEVELS, "all"], default="all")
    parser.add_argument("--thickness-mm", type=float, default=2.0)
    parser.add_argument(
        "--output-dir", type=Path, default=MESH_DIR, help="default: the meshes/ package"
    )
    args = parser.parse_args(argv)
    levels = list(LEVELS) if args.level == "all" else [args.level]
    geometry = DogboneGeometry(thickness=args.thickness_mm)
    for level in levels:
        path = build_mesh(level, geometry, args.output_dir / mesh_filename(level, geometry))
        size_kb = path.stat().st_size / 1024
        print(f"{level:8s} {LEVELS[level].n_hex():6d} Hex8  {size_kb:7.0f} kB  {path}")


if __name__ == "__main__":
    main()
