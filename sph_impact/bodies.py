"""Particle generation: bodies on a cubic lattice of spacing dx, and the initial state.

Each particle carries the volume dx^3 and mass rho0 dx^3. Lattice points sit at
(k + 1/2) dx from a body's faces, so a box of n dx has exactly n layers and its surface is
where the material's surface is. Encastre edges clamp ceil(2h/dx) layers at the lateral faces
of a box: the clamp then spans a full kernel support and acts on its neighbours as rigid
material, not as a thin row.
"""

from __future__ import annotations

import math

import numpy as np

from material import layout
from material.elasticity import moduli
from material.fileio import InputError
from material.params import Material
from material.thermal import energy_from_temperature
from sph_impact import kernels
from sph_impact import numerics as nm
from sph_impact.case import Body, ImpactCase
from sph_impact.state import RigidSphere, State, allocate


def lattice(n_cells: tuple[int, int, int], dx: float, center: np.ndarray) -> np.ndarray:
    axes = [(np.arange(k) + 0.5 - 0.5 * k) * dx + c for k, c in zip(n_cells, center,
                                                                     strict=True)]
    return np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)


# A body needs this many particles across each of its dimensions. One layer has no interior
# for a gradient to act on: a 10 mm spacing gave a three-particle Taylor bar that "ran" to a
# meaningless result, and a plate one particle thick ran away in energy. Two is a floor
# against such degenerate input, not an accuracy guide (docs/sph.md: the paper's own
# resolution, 4 particles through the plate, is already far from converged).
MIN_PARTICLES_ACROSS = 2


def _extents(body: Body) -> tuple[tuple[str, float], ...]:
    """The dimensions a body's lattice spans, by name, in the order of its lattice axes."""
    if body.kind == "box":
        return tuple(zip(("x size", "y size", "z size"), body.size_m, strict=True))
    d = ("diameter", body.diameter_m)
    if body.kind == "cylinder":
        return d, d, ("length", body.length_m)
    return d, d, d


def _counts(body: Body, dx: float) -> tuple[int, int, int]:
    return tuple(max(1, round(s / dx)) for _, s in _extents(body))


def check_resolution(case: ImpactCase) -> None:
    """InputError naming the case, the body and the dimension where the spacing leaves
    fewer than MIN_PARTICLES_ACROSS particles, or clamps a whole plate at its edges."""
    dx = case.spacing_m
    h = case.numerics.h_over_dx * dx
    for b in case.bodies:
        if b.kind == "rigid_sphere":
            continue  # an analytic surface: no particles
        (what, size), n = min(zip(_extents(b), _counts(b, dx), strict=True),
                              key=lambda pair: pair[0][1])  # the thinnest dimension
        if n < MIN_PARTICLES_ACROSS:
            raise InputError(
                f"{case.source}: spacing_mm: expected at most "
                f"{size / MIN_PARTICLES_ACROSS / 1e-3:g} ({MIN_PARTICLES_ACROSS} particles "
                f"across the {size / 1e-3:g} mm {what} of body '{b.name}'), got "
                f"{dx / 1e-3:g} ({n} particle)")
        if b.encastre == "edges" and _clamped(b, body_points(b, dx), dx, h).all():
            layers = math.ceil(kernels.SUPPORT * h / dx - 1e-9)
            raise InputError(
                f"{case.source}: spacing_mm: expected a smaller spacing than {dx / 1e-3:g}: "
                f"the encastre edges of body '{b.name}' ({layers} layers, a kernel support, "
                f"at each lateral face) clamp every particle of it")


def body_points(body: Body, dx: float) -> np.ndarray:
    """Particle positions of a deformable body [m]."""
    c = np.asarray(body.center_m)
    counts = _counts(body, dx)
    if body.kind == "box":
        return lattice(counts, dx, c)
    d = body.diameter_m
    if body.kind == "cylinder":
        pts = lattice(counts, dx, c)
        r2 = (pts[:, 0] - c[0]) ** 2 + (pts[:, 1] - c[1]) ** 2
        return pts[r2 <= (0.5 * d) ** 2]
    pts = lattice(counts, dx, c)
    return pts[np.sum((pts - c) ** 2, axis=1) <= (0.5 * d) ** 2]


def p_wave_speed(mat: Material, T: float) -> float:
    """sqrt(c0^2 + 4 G / 3 rho0): the longitudinal speed of the EOS plus shear elasticity."""
    p = mat.packed()
    _, G, _ = moduli(p, T, 0.0)
    return math.sqrt(mat.c0_m_per_s**2 + 4.0 * G / (3.0 * p[layout.RHO]))


def _clamped(body: Body, pts: np.ndarray, dx: float, h: float) -> np.ndarray:
    if body.encastre != "edges":
        return np.zeros(len(pts), bool)
    band = math.ceil(kernels.SUPPORT * h / dx - 1e-9) * dx
    rel = np.abs(pts - np.asarray(body.center_m))
    half = 0.5 * np.asarray(body.size_m)
    return (rel[:, 0] > half[0] - band) | (rel[:, 1] > half[1] - band)


def build_state(case: ImpactCase) -> State:
    """The initial state of a case (InputError first where its resolution is degenerate)."""
    check_resolution(case)
    num_cfg = case.numerics
    dx = case.spacing_m
    h = num_cfg.h_over_dx * dx
    kind = kernels.NAMES[num_cfg.kernel]
    deformable = [b for b in case.bodies if b.kind != "rigid_sphere"]
    names = []
    for b in case.bodies:
        if b.material.name not in names:
            names.append(b.material.name)
    mats = {b.material.name: b.material for b in case.bodies}
    materials = np.stack([mats[n].packed() for n in names])
    points = [body_points(b, dx) for b in deformable]
    n = sum(len(p) for p in points)
    state = allocate(n, materials, h, dx, kind)
    speeds = [np.asarray(b.velocity_m_s) for b in case.bodies]
    at = 0
    for b, pts in zip(deformable, points, strict=True):
        sl = slice(at, at + len(pts))
        at += len(pts)
        mi = names.index(b.material.name)
        p = materials[mi]
        rho0 = p[layout.RHO]
        state.x[sl] = pts
        state.v[sl] = b.velocity_m_s
        state.v_hold[sl] = b.velocity_m_s
        state.m[sl] = rho0 * dx**3
        state.rho[sl] = rho0
        state.T[sl] = b.temperature_K
        state.e_th[sl] = energy_from_temperature(p, b.temperature_K)
        state.mat[sl] = mi
        state.body[sl] = case.bodies.index(b)
        hold = np.zeros((len(pts), 3), bool)
        for axis in b.hold:
            hold[:, "xyz".index(axis)] = True
        hold[_clamped(b, pts, dx, h)] = True
        state.hold[sl] = hold
        # penalty stiffness from the target's longitudinal speed plus the shock it will carry
        v_rel = max(float(np.linalg.norm(u - np.asarray(b.velocity_m_s))) for u in speeds)
        c_k = p_wave_speed(b.material, b.temperature_K) + b.material.eos.s * v_rel
        state.k_contact[sl] = num_cfg.contact_stiffness * rho0 * dx**3 * c_k**2 / (dx * h)
    state.v = np.where(state.hold, state.v_hold, state.v)
    for b in case.bodies:
        if b.kind == "rigid_sphere":
            vel = np.asarray(b.velocity_m_s, float)
            speed = np.linalg.norm(vel)
            axis = vel / speed if (b.constrained and speed > 0) else np.zeros(3)
            r = 0.5 * b.diameter_m
            state.sphere = RigidSphere(
                center=np.asarray(b.center_m, float), velocity=vel.copy(), accel=np.zeros(3),
                radius=r, mass=b.material.elasticity.rho_kg_per_m3 * 4.0 / 3.0 * math.pi * r**3,
                axis=axis)
    state.walls = np.array([list(w.point_m) + list(w.normal) for w in case.walls],
                           float).reshape(-1, 6)
    w_dx = kernels.w(dx, h, kind) if num_cfg.artificial_stress_eps > 0 else 0.0
    state.num = nm.pack(num_cfg.av_alpha, num_cfg.av_beta, num_cfg.av_eta,
                        num_cfg.artificial_stress_eps, num_cfg.artificial_stress_n, w_dx,
                        case.friction, num_cfg.cfl, 0.5 * dx, num_cfg.av_switch == "balsara")
    for d, span in enumerate(case.periodic_m):
        if span is not None:
            state.origin[d], state.period[d] = span[0], span[1] - span[0]
    rigid = state.sphere is not None or len(state.walls) > 0
    state.omega_contact = float(np.sqrt(np.max(state.k_contact / state.m))) if rigid else 0.0
    return state
