"""Case files: the whole configuration of a run, as frozen dataclasses read from TOML.

SI inside; the TOML keys carry their unit (mm, us, km/s or m/s, K)::

    name = "test1"
    spacing_mm = 0.4            # particle spacing of every body
    end_time_us = 6.0
    friction = 0.3              # Coulomb coefficient against rigid surfaces (paper §2.5)
    analysis = "impact"         # impact | taylor | none: which results are measured
    [numerics]                  # optional, see Numerics
    [[body]]
    name = "plate"  kind = "box"  material = "table7"
    size_mm = [10, 10, 2]  center_mm = [0, 0, -1]  temperature_K = 296
    encastre = "edges"          # lateral faces clamped (paper §2.5); or "none"
    hold = ["x", "y"]           # velocity components held at their initial value
    [[body]]
    name = "projectile"  kind = "rigid_sphere"  material = "al2024_t351"
    diameter_mm = 1.5  center_mm = [0, 0, 0.8]  velocity_km_s = [0, 0, -1.93]
    constrained = true          # moves only along its initial velocity (the paper's model)
    [[wall]]                    # rigid plane: a point on it and the normal into the bodies
    point_mm = [0, 0, 0]  normal = [0, 0, 1]
    [periodic]                  # optional periodic axes: x_mm = [lo, hi] (wave tests)

Body kinds: box, cylinder (axis z: diameter_mm, length_mm), sphere (deformable), rigid_sphere.
``material``: a file in sph_impact/materials (without .toml), a preset of material/presets or
a TOML path relative to the case file, all in the schema of material/presets/table7.toml.
"""

from __future__ import annotations

import dataclasses
import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

from material import params
from material.fileio import InputError
from sph_impact.kernels import NAMES as KERNEL_NAMES

MATERIAL_DIR = Path(__file__).resolve().parent / "materials"
KINDS = ("box", "cylinder", "sphere", "rigid_sphere")
ANALYSES = ("impact", "taylor", "none")
MM, US = 1e-3, 1e-6


@dataclass(frozen=True)
class Numerics:
    kernel: str = "cubic_spline"
    h_over_dx: float = 1.3  # as PySPH's impact examples; ~75 neighbours with the cubic spline
    cfl: float = 0.3
    av_alpha: float = 1.0  # Monaghan & Gingold 1983, for shocks
    av_beta: float = 2.0
    av_eta: float = 0.1
    av_switch: str = "balsara"  # or "none": Balsara 1995 limiter, see viscosity.py
    artificial_stress_eps: float = 0.3  # Monaghan 2000
    artificial_stress_n: float = 4.0
    contact_stiffness: float = 5.0  # kappa of contact.py
    checkpoint_every: int = 500  # steps
    checkpoint_every_s: float = 60.0  # wall seconds: a killed long run loses at most this
    history_every: int = 5  # steps between history.csv rows
    frames: int = 5  # VTU/PNG frames over the run (first and last included), at least
    frame_every_us: float = 0.0  # > 0: a frame every this many us, when that gives more
    max_energy_error_percent: float = 25.0  # beyond this the run is stopped as runaway
    # Impacts after perforation (docs/sph.md, "Long runs"): the closure measure every
    # closure_every_us; departed debris and the projectile taken out every departure_every_us
    # (0: never); the run stops once the hole has read closed, or open with its throat and
    # line-of-sight area within settle_fraction of their largest value, over the last
    # settle_window_us (0: run to the end time). 40 us: test 1 at 0.4 mm read closed for
    # spells of 5, 15 and 17 us and opened again after each (docs/healing.md).
    closure_every_us: float = 1.0
    departure_every_us: float = 1.0
    settle_window_us: float = 40.0
    settle_fraction: float = 0.02


@dataclass(frozen=True)
class Body:
    name: str
    kind: str
    material: params.Material
    center_m: tuple[float, float, float] = (0.0, 0.0, 0.0)
    velocity_m_s: tuple[float, float, float] = (0.0, 0.0, 0.0)
    temperature_K: float = 296.0
    size_m: tuple[float, float, float] | None = None
    diameter_m: float | None = None
    length_m: float | None = None
    encastre: str = "none"
    hold: tuple[str, ...] = ()
    constrained: bool = True


@dataclass(frozen=True)
class Wall:
    point_m: tuple[float, float, float]
    normal: tuple[float, float, float]


CONTACT_FRICTION = 0.3  # Coulomb coefficient against rigid surfaces (paper §2.5)


@dataclass(frozen=True)
class ImpactCase:
    name: str
    spacing_m: float
    end_time_s: float
    bodies: tuple[Body, ...]
    walls: tuple[Wall, ...] = ()
    friction: float = CONTACT_FRICTION
    analysis: str = "impact"
    numerics: Numerics = field(default_factory=Numerics)
    periodic_m: tuple[tuple[float, float] | None, ...] = (None, None, None)  # [lo, hi) per axis
    source: str = "<memory>"

    def with_overrides(self, spacing_mm: float | None = None, end_us: float | None = None
                       ) -> ImpactCase:
        """The CLI's --spacing-mm and --end-us."""
        out = self
        if spacing_mm is not None:
            out = dataclasses.replace(out, spacing_m=_positive(spacing_mm, self.source,
                                                                "spacing_mm") * MM)
        if end_us is not None:
            out = dataclasses.replace(out, end_time_s=_positive(end_us, self.source,
                                                                 "end_time_us") * US)
        return out


def _fail(source: str, key: str, expected: str, got: object) -> None:
    raise InputError(f"{source}: {key}: expected {expected}, got {got!r}")


def _positive(value: object, source: str, key: str) -> float:
    if not isinstance(value, int | float) or isinstance(value, bool) or not value > 0:
        _fail(source, key, "a number > 0", value)
    return float(value)


def _nonnegative(value: object, source: str, key: str) -> float:
    if not isinstance(value, int | float) or isinstance(value, bool) or not value >= 0:
        _fail(source, key, "a number >= 0", value)
    return float(value)


def _vector(value: object, source: str, key: str) -> tuple[float, float, float]:
    if (not isinstance(value, list) or len(value) != 3
            or not all(isinstance(v, int | float) and not isinstance(v, bool) for v in value)):
        _fail(source, key, "a list of 3 numbers", value)
    return tuple(float(v) for v in value)


def resolve_material(name: str, base: Path | None, source: str, key: str) -> params.Material:
    """sph_impact/materials/NAME.toml, a material preset, or a path relative to the case."""
    candidates = [MATERIAL_DIR / f"{name}.toml"]
    if base is not None:
        candidates.append(base / name)
    candidates.append(Path(name))
    for path in candidates:
        if path.is_file():
            return params.load(path)
    try:
        return params.load(name)
    except params.ParameterError:
        known = sorted(p.stem for p in MATERIAL_DIR.glob("*.toml"))
        _fail(source, key, f"a material file or one of {known} or a preset", name)
    raise AssertionError  # unreachable


_BODY_KEYS = {"name", "kind", "material", "center_mm", "velocity_km_s", "velocity_m_s",
              "temperature_K", "size_mm", "diameter_mm", "length_mm", "encastre", "hold",
              "constrained"}
_NEEDS = {"box": ("size_mm",), "cylinder": ("diameter_mm", "length_mm"),
          "sphere": ("diameter_mm",), "rigid_sphere": ("diameter_mm",)}


def _body(doc: dict, k: int, base: Path | None, source: str) -> Body:
    pre = f"body[{k}]"
    if not isinstance(doc, dict):
        _fail(source, pre, "a table [[body]]", doc)
    for key in doc:
        if key not in _BODY_KEYS:
            _fail(source, f"{pre}.{key}", f"one of {sorted(_BODY_KEYS)}", key)
    kind = doc.get("kind")
    if kind not in KINDS:
        _fail(source, f"{pre}.kind", f"one of {KINDS}", kind)
    for key in ("material",) + _NEEDS[kind]:
        if key not in doc:
            raise InputError(f"{source}: {pre}.{key}: missing")
    if "velocity_km_s" in doc and "velocity_m_s" in doc:
        _fail(source, f"{pre}.velocity_km_s", "one of velocity_km_s or velocity_m_s", "both")
    velocity = (0.0, 0.0, 0.0)
    if "velocity_km_s" in doc:
        velocity = tuple(1e3 * v for v in _vector(doc["velocity_km_s"], source,
                                                    f"{pre}.velocity_km_s"))
    elif "velocity_m_s" in doc:
        velocity = _vector(doc["velocity_m_s"], source, f"{pre}.velocity_m_s")
    encastre = doc.get("encastre", "none")
    if encastre not in ("none", "edges"):
        _fail(source, f"{pre}.encastre", "'none' or 'edges'", encastre)
    hold = doc.get("hold", [])
    if not isinstance(hold, list) or not set(hold) <= {"x", "y", "z"}:
        _fail(source, f"{pre}.hold", "a list drawn from 'x', 'y', 'z'", hold)
    constrained = doc.get("constrained", True)
    if not isinstance(constrained, bool):
        _fail(source, f"{pre}.constrained", "true or false", constrained)
    material = doc["material"]
    if not isinstance(material, str):
        _fail(source, f"{pre}.material", "a name or path", material)
    size = doc.get("size_mm")
    return Body(
        name=str(doc.get("name", f"body{k}")), kind=kind,
        material=resolve_material(material, base, source, f"{pre}.material"),
        center_m=tuple(MM * c for c in _vector(doc.get("center_mm", [0, 0, 0]), source,
                                                f"{pre}.center_mm")),
        velocity_m_s=velocity,
        temperature_K=_positive(doc.get("temperature_K", 296.0), source, f"{pre}.temperature_K"),
        size_m=None if size is None else tuple(
            MM * _positive(v, source, f"{pre}.size_mm")
            for v in _vector(size, source, f"{pre}.size_mm")),
        diameter_m=None if "diameter_mm" not in doc else MM * _positive(
            doc["diameter_mm"], source, f"{pre}.diameter_mm"),
        length_m=None if "length_mm" not in doc else MM * _positive(
            doc["length_mm"], source, f"{pre}.length_mm"),
        encastre=encastre, hold=tuple(hold), constrained=constrained)


def _numerics(doc: object, source: str) -> Numerics:
    if not isinstance(doc, dict):
        _fail(source, "numerics", "a table", doc)
    fields = {f.name: f for f in dataclasses.fields(Numerics)}
    values = {}
    for key, value in doc.items():
        if key not in fields:
            _fail(source, f"numerics.{key}", f"one of {sorted(fields)}", key)
        default = fields[key].default
        if isinstance(default, str):
            allowed = sorted(KERNEL_NAMES) if key == "kernel" else ["balsara", "none"]
            if value not in allowed:
                _fail(source, f"numerics.{key}", f"one of {allowed}", value)
        elif isinstance(default, int):
            if not isinstance(value, int) or isinstance(value, bool) or value < 1:
                _fail(source, f"numerics.{key}", "an integer >= 1", value)
        elif (not isinstance(value, int | float) or isinstance(value, bool) or value < 0
              or (key in ("h_over_dx", "cfl") and value == 0)):
            _fail(source, f"numerics.{key}", "a number >= 0 (> 0 for h_over_dx, cfl)", value)
        values[key] = value
    return Numerics(**values)


_TOP_KEYS = {"name", "spacing_mm", "end_time_us", "friction", "analysis", "numerics", "body",
             "wall", "description", "periodic"}


def from_dict(doc: dict, source: str, base: Path | None = None) -> ImpactCase:
    for key in doc:
        if key not in _TOP_KEYS:
            _fail(source, key, f"one of {sorted(_TOP_KEYS)}", key)
    for key in ("spacing_mm", "end_time_us", "body"):
        if key not in doc:
            raise InputError(f"{source}: {key}: missing")
    if not isinstance(doc["body"], list) or not doc["body"]:
        _fail(source, "body", "one or more [[body]] tables", doc["body"])
    bodies = tuple(_body(b, k, base, source) for k, b in enumerate(doc["body"]))
    if sum(b.kind == "rigid_sphere" for b in bodies) > 1:
        _fail(source, "body", "at most one rigid_sphere", "several")
    if all(b.kind == "rigid_sphere" for b in bodies):
        _fail(source, "body", "at least one deformable body", "only rigid ones")
    walls = []
    raw_walls = doc.get("wall", [])
    if not isinstance(raw_walls, list):
        _fail(source, "wall", "[[wall]] tables", raw_walls)
    for k, wdoc in enumerate(raw_walls):
        if not isinstance(wdoc, dict) or set(wdoc) != {"point_mm", "normal"}:
            _fail(source, f"wall[{k}]", "a table with point_mm and normal", wdoc)
        normal = _vector(wdoc["normal"], source, f"wall[{k}].normal")
        norm = sum(c * c for c in normal) ** 0.5
        if norm == 0:
            _fail(source, f"wall[{k}].normal", "a non-zero vector", list(normal))
        walls.append(Wall(tuple(MM * c for c in _vector(wdoc["point_mm"], source,
                                                          f"wall[{k}].point_mm")),
                          tuple(c / norm for c in normal)))
    friction = _nonnegative(doc.get("friction", CONTACT_FRICTION), source, "friction")
    analysis = doc.get("analysis", "impact")
    if analysis not in ANALYSES:
        _fail(source, "analysis", f"one of {ANALYSES}", analysis)
    per_doc = doc.get("periodic", {})
    if not isinstance(per_doc, dict) or not set(per_doc) <= {"x_mm", "y_mm", "z_mm"}:
        _fail(source, "periodic", "a table with x_mm, y_mm or z_mm = [lo, hi]", per_doc)
    periodic = []
    for axis in "xyz":
        span = per_doc.get(f"{axis}_mm")
        if span is not None:
            if (not isinstance(span, list) or len(span) != 2
                    or not all(isinstance(v, int | float) for v in span) or span[1] <= span[0]):
                _fail(source, f"periodic.{axis}_mm", "[lo, hi] with hi > lo", span)
            span = (MM * span[0], MM * span[1])
        periodic.append(span)
    return ImpactCase(
        periodic_m=tuple(periodic),
        name=str(doc.get("name", Path(source).stem)),
        spacing_m=MM * _positive(doc["spacing_mm"], source, "spacing_mm"),
        end_time_s=US * _positive(doc["end_time_us"], source, "end_time_us"),
        bodies=bodies, walls=tuple(walls), friction=friction, analysis=analysis,
        numerics=_numerics(doc.get("numerics", {}), source), source=source)


def load_case(path: str | Path) -> ImpactCase:
    """Read a TOML case file; errors are InputError with one line naming file and key."""
    path = Path(path)
    if not path.is_file():
        raise InputError(f"{path}: file not found")
    try:
        doc = tomllib.loads(path.read_text())
    except tomllib.TOMLDecodeError as exc:
        raise InputError(f"{path}: not valid TOML: {exc}") from None
    return from_dict(doc, str(path), path.parent)


# --- the paper's impact tests and the Taylor bar as cases ---------------------------------

PLATE_MM = 12.0  # in-plane plate size; docs/sph.md, "Plate size", gives the sensitivity run
# Frames of a paper test: one every 20 us (an animation of the hole), at least `frames`.
IMPACT_NUMERICS = Numerics(frame_every_us=20.0)
# An impact's default end time: the melt's elastic snap-back closes a puncture in 25-300 us
# (healing-notes §1.3, §4.1); the stop rule of Numerics ends a run that settles before.
HEALING_END_US = 300.0
TAYLOR_D0_MM, TAYLOR_L0_MM, TAYLOR_T0_K = 7.62, 25.4, 295.0  # validation.md §C
TAYLOR_END_US = 80.0  # the bar has stopped deforming by then (docs/sph.md)


def default_impact_spacing_mm(thickness_mm: float, projectile_diameter_mm: float) -> float:
    """Ten particles through the plate and eight across the projectile, whichever is finer."""
    return min(thickness_mm / 10.0, projectile_diameter_mm / 8.0)


def paper_test_case(velocity_km_s: float, thickness_mm: float, projectile_diameter_mm: float,
                    spacing_mm: float | None = None, end_us: float | None = None,
                    plate_mm: float = PLATE_MM, material: str = "table7",
                    projectile_material: str = "al2024_t351", rigid_projectile: bool = True,
                    friction: float = CONTACT_FRICTION, name: str | None = None,
                    offset_mm: tuple[float, float] = (0.0, 0.0)) -> ImpactCase:
    """The paper's model of an impact test (§2.5): a plate with encastre edges at 23 °C hit
    at normal incidence by an aluminium sphere, rigid and constrained to the plate normal
    (or deformable). The plate lies in z in [-t, 0]; the shot travels along -z, through
    (x, y) = offset_mm from the plate's centre (the shot line against the particle lattice:
    sph_impact.sweep.impact_offset_mm)."""
    src = f"paper test v={velocity_km_s} km/s t={thickness_mm} mm"
    t = _positive(thickness_mm, src, "thickness_mm")
    d = _positive(projectile_diameter_mm, src, "projectile_diameter_mm")
    v = _positive(velocity_km_s, src, "velocity_km_s")
    dx = spacing_mm if spacing_mm is not None else default_impact_spacing_mm(t, d)
    dx = _positive(dx, src, "spacing_mm")
    ox, oy = (float(o) for o in offset_mm)
    if not (math.isfinite(ox) and math.isfinite(oy)) or max(abs(ox), abs(oy)) > dx:
        raise ValueError(f"{src}: offset_mm: expected within one spacing ({dx:g} mm) of the "
                         f"plate's centre, got ({ox:g}, {oy:g})")
    end = end_us if end_us is not None else HEALING_END_US
    plate = Body("plate", "box", resolve_material(material, None, src, "material"),
                 center_m=(0.0, 0.0, -0.5 * t * MM), temperature_K=296.0,
                 size_m=(plate_mm * MM, plate_mm * MM, t * MM), encastre="edges")
    gap = 0.05 * dx  # the sphere starts just clear of the first layer's contact radius
    proj = Body("projectile", "rigid_sphere" if rigid_projectile else "sphere",
                resolve_material(projectile_material, None, src, "projectile_material"),
                center_m=(ox * MM, oy * MM,
                          (0.5 * d + (gap if rigid_projectile else 0.5 * dx)) * MM),
                velocity_m_s=(0.0, 0.0, -1e3 * v), temperature_K=296.0, diameter_m=d * MM)
    return ImpactCase(name=name or f"impact_v{v:g}_t{t:g}", spacing_m=dx * MM,
                      end_time_s=_positive(end, src, "end_us") * US, bodies=(plate, proj),
                      friction=friction, analysis="impact", source=src,
                      numerics=IMPACT_NUMERICS)


# A weak shock and compression-dominated plastic flow: the viscosity of PySPH's own Taylor bar
# example (alpha = beta = 0.5) and no artificial stress. With the impact settings (alpha = 1,
# beta = 2, eps = 0.3) the bar comes out 3-4 % longer and its foot 8-10 % narrower.
TAYLOR_NUMERICS = Numerics(av_alpha=0.5, av_beta=0.5, artificial_stress_eps=0.0)
# The bar meets the anvil with the code's one contact law, CONTACT_FRICTION (the case files'
# default for rigid surfaces, the paper's §2.5 value): the experiments fired dry copper
# at a hardened steel anvil, and a frictionless wall lets the lip slide out freely (its foot
# grew with resolution, +18 % at D/16). With the friction the foot is within 8 % and the
# length 0.6-1.8 points further off at D/16 (docs/validation.md, Taylor bar).
TAYLOR_WALL_FRICTION = CONTACT_FRICTION


def taylor_end_us(length_mm: float) -> float:
    """The Taylor bar's default end time: TAYLOR_END_US, scaled with the length beyond §C's."""
    return TAYLOR_END_US * max(1.0, length_mm / TAYLOR_L0_MM)


def taylor_case(velocity_m_s: float, spacing_mm: float | None = None,
                end_us: float | None = None, friction: float = TAYLOR_WALL_FRICTION,
                diameter_mm: float = TAYLOR_D0_MM, length_mm: float = TAYLOR_L0_MM,
                temperature_K: float = TAYLOR_T0_K) -> ImpactCase:
    """A copper Taylor bar on a rigid wall at z = 0 with Coulomb friction `friction`
    (0: frictionless): validation.md §C's bar unless diameter_mm, length_mm and
    temperature_K say otherwise (the other published tests:
    sph_impact/data/taylor_ofhc_copper.csv). The default spacing is D / 16, rounded to
    whole layers along the bar; the default end time 80 us, when §C's bar has stopped
    deforming, scaled with the length for longer bars."""
    src = f"taylor bar v={velocity_m_s} m/s"
    v = _positive(velocity_m_s, src, "velocity_m_s")
    mu = _nonnegative(friction, src, "wall_friction")
    d = _positive(diameter_mm, src, "diameter_mm")
    length = _positive(length_mm, src, "length_mm")
    T0 = _positive(temperature_K, src, "temperature_K")
    end = _positive(end_us if end_us is not None else taylor_end_us(length), src, "end_us")
    dx = _positive(spacing_mm if spacing_mm is not None else d / 16.0, src, "spacing_mm")
    dx = length / max(1, round(length / dx))  # whole layers along the bar
    bar = Body("bar", "cylinder", resolve_material("ofhc_copper", None, src, "material"),
               center_m=(0.0, 0.0, 0.5 * length * MM), velocity_m_s=(0.0, 0.0, -v),
               temperature_K=T0, diameter_m=d * MM, length_m=length * MM)
    return ImpactCase(name=f"taylor_{v:g}", spacing_m=dx * MM, end_time_s=end * US,
                      bodies=(bar,), walls=(Wall((0.0, 0.0, 0.0), (0.0, 0.0, 1.0)),),
                      friction=mu, analysis="taylor", numerics=TAYLOR_NUMERICS,
                      source=src)
