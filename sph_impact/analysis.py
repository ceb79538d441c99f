"""What a run measured: projectile velocities, perforation, hole and melt-zone diameters for
impacts (see :mod:`output` for the hole measurement), final length and foot diameter for the
Taylor bar, and the energy accounts."""

from __future__ import annotations

import numpy as np

from material import layout
from sph_impact import closure, output
from sph_impact.case import ImpactCase
from sph_impact.state import State, sphere_velocity_at_step, velocity_at_step


def plate_body(case: ImpactCase) -> int:
    """Index of the plate: the first box body."""
    return next(k for k, b in enumerate(case.bodies) if b.kind == "box")


def projectile_index(case: ImpactCase) -> int | None:
    for k, b in enumerate(case.bodies):
        if b.kind in ("rigid_sphere", "sphere"):
            return k
    return None


def _shot_direction(case: ImpactCase) -> np.ndarray:
    k = projectile_index(case)
    v = np.asarray(case.bodies[k].velocity_m_s)
    return v / np.linalg.norm(v)


def projectile_velocity(state: State, case: ImpactCase) -> float:
    """Velocity of the projectile along the shot direction [m/s] (mass-weighted if deformable)."""
    k = projectile_index(case)
    if k is None:
        return 0.0
    d = _shot_direction(case)
    if case.bodies[k].kind == "rigid_sphere":
        return float(sphere_velocity_at_step(state) @ d)
    mass, momentum, _ = _body_moments(state, k)
    return float(momentum @ d / mass)


def projectile_position(state: State, case: ImpactCase) -> np.ndarray:
    """Centre of the projectile [m] (of mass if deformable)."""
    k = projectile_index(case)
    if case.bodies[k].kind == "rigid_sphere":
        return state.sphere.center
    mass, _, moment = _body_moments(state, k)
    return moment / mass


def _body_moments(state: State, k: int) -> tuple[float, np.ndarray, np.ndarray]:
    """Mass, momentum and first moment of body k, its particles taken out of the run
    (state.removed_by_body, flying on at the velocity they left with) included."""
    sel = state.body == k
    m = state.m[sel]
    mass = float(m.sum())
    momentum = np.sum(m[:, None] * velocity_at_step(state)[sel], axis=0)
    moment = np.sum(m[:, None] * state.x[sel], axis=0)
    if k < len(state.removed_by_body):
        r = state.removed_by_body[k]
        mass += float(r[0])
        momentum = momentum + r[1:4]
        moment = moment + r[4:7] + r[1:4] * state.t - r[7:10]
    return mass, momentum, moment


def projectile_passed(state: State, case: ImpactCase) -> bool:
    """The projectile is through (wholly beyond the exit face and moving on) or has stopped
    or turned back: what the plate does from here is its own."""
    k = projectile_index(case)
    plate = case.bodies[plate_body(case)]
    d = _shot_direction(case)
    v = projectile_velocity(state, case)
    z_exit = plate.center_m[2] - 0.5 * plate.size_m[2]
    beyond = float((projectile_position(state, case)[2] - z_exit) * d[2])
    return v <= 0.0 or beyond > 0.5 * case.bodies[k].diameter_m


def plate_mass_lost_kg(state: State, initial: State, case: ImpactCase) -> float:
    """The plate's mass as built less what is still held by it (closure.held_by_plate over
    the whole plate): detached debris, in the run or taken out of it."""
    k = plate_body(case)
    sel = state.body == k
    held = closure.held_by_plate(state.x[sel], state.dx, plate_anchors(state, case))
    return float(initial.m[initial.body == k].sum() - state.m[sel][held].sum())


def plate_anchors(state: State, case: ImpactCase) -> np.ndarray:
    """closure.anchors of the plate's particles (in the order of state.body == plate)."""
    k = plate_body(case)
    plate = case.bodies[k]
    sel = state.body == k
    return closure.anchors(state.x[sel], state.hold[sel], plate.center_m[:2],
                           0.5 * min(plate.size_m[:2]), state.dx)


def plate_closure(state: State, case: ImpactCase, axis_xy: tuple[float, float]
                  ) -> closure.Closure:
    """The closure measures of the plate in a column of three projectile diameters."""
    sel = state.body == plate_body(case)
    return closure.measure(state.x[sel], axis_xy, state.dx,
                           3.0 * case.bodies[projectile_index(case)].diameter_m,
                           plate_anchors(state, case))


def _layer_xy(state: State, initial: State, case: ImpactCase, layer: str) -> np.ndarray:
    """Current (x, y) of the plate particles of a Lagrangian layer that are not debris."""
    k = plate_body(case)
    plate = case.bodies[k]
    z_top = plate.center_m[2] + 0.5 * plate.size_m[2]
    t = plate.size_m[2]
    z0 = np.empty(initial.n)
    z0[initial.pid] = initial.x[:, 2]
    z0 = z0[state.pid]
    sel = state.body == k
    dx = state.dx
    if layer == "entry":
        sel &= z0 > z_top - 2.0 * dx
    elif layer == "exit":
        sel &= z0 < z_top - t + 2.0 * dx
    sel &= np.abs(state.x[:, 2] - z0) < t  # debris has moved more than a plate thickness
    return state.x[sel, :2], sel


def through_hole_area(state: State, initial: State, case: ImpactCase,
                      axis_xy: tuple[float, float], layer: str = "all") -> float:
    xy, _ = _layer_xy(state, initial, case, layer)
    reach = 3.0 * case.bodies[projectile_index(case)].diameter_m
    return output.open_area(xy, axis_xy, state.dx, reach)[0]


def melt_zone_diameter(state: State, initial: State, case: ImpactCase,
                       axis_xy: tuple[float, float], face: str = "exit") -> float:
    """Equivalent diameter of a face's open hole plus its melted particles (T at or above
    the Johnson–Cook melting temperature), as one region around the axis; face "entry" or
    "exit"."""
    xy, sel = _layer_xy(state, initial, case, face)
    reach = 3.0 * case.bodies[projectile_index(case)].diameter_m
    area_hole, covered = output.open_area(xy, axis_xy, state.dx, reach)
    p = state.materials[state.mat[sel]]
    molten = state.T[sel] >= p[:, layout.THETA_MELT]
    if not molten.any():
        return output.equivalent_diameter(area_hole)
    area_melt, covered_melt = output.open_area(xy[molten], axis_xy, state.dx, reach)
    cell = output.GRID * state.dx
    n_cells = np.sum(covered_melt & covered)  # molten and part of the face
    return output.equivalent_diameter(area_hole + n_cells * cell * cell)


def _extent_and_foot_radius(state: State, wall: np.ndarray, axis_xy: tuple[float, float]
                            ) -> tuple[float, float]:
    """Particle-centre extent normal to the wall and the largest distance from the axis in
    the bottom layer (within half a spacing of the lowest particle) [m]."""
    height = (state.x - wall[:3]) @ wall[3:]
    r = np.sqrt(np.sum((state.x[:, :2] - np.asarray(axis_xy)) ** 2, axis=1))
    bottom = height - height.min() < 0.5 * state.dx
    return float(np.ptp(height)), float(r[bottom].max())


def energies(state: State) -> dict[str, float]:
    """Energy accounts [J] at t^{n+1}; balance = total - initial - boundary work."""
    v = velocity_at_step(state)
    ke = 0.5 * float(np.sum(state.m * np.sum(v * v, axis=1)))
    if state.sphere is not None:
        vs = sphere_velocity_at_step(state)
        ke += 0.5 * state.sphere.mass * float(vs @ vs)
    return {"kinetic_J": ke, "internal_J": float(state.m @ state.e),
            "plastic_work_J": float(state.m @ state.w_p),
            "friction_heat_J": state.heat_friction, "contact_J": state.energy_contact,
            "boundary_work_J": state.work_boundary, "removed_J": state.energy_removed}


def total_energy_J(en: dict[str, float]) -> float:
    """The energy the balance keeps: kinetic, internal, contact and what departed pieces
    took out of the run (:func:`sph_impact.state.remove`)."""
    return en["kinetic_J"] + en["internal_J"] + en["contact_J"] + en["removed_J"]


def balance_percent(en: dict[str, float], initial_J: float) -> float:
    """Energy balance error [%]: total - initial - boundary work, over the initial total."""
    return 100.0 * (total_energy_J(en) - initial_J - en["boundary_work_J"]) / initial_J


def result(case: ImpactCase, state: State, initial: State, meta: dict,
           axis_xy: tuple[float, float]) -> dict:
    en = energies(state)
    balance = balance_percent(en, meta["e0"])
    out = {"case": case.name, "particles": initial.n, "steps": state.step,
           "end_time_us": state.t * 1e6, "spacing_mm": state.dx * 1e3,
           "energy": {**en, "initial_total_J": meta["e0"], "balance_error_percent": balance},
           "max_temperature_K": float(state.T.max()) if state.n else None}
    if case.analysis == "impact" and projectile_index(case) is not None:
        k = plate_body(case)
        plate = case.bodies[k]
        d = _shot_direction(case)
        v_in = float(np.linalg.norm(case.bodies[projectile_index(case)].velocity_m_s))
        v_out = projectile_velocity(state, case)
        z_exit = plate.center_m[2] - 0.5 * plate.size_m[2]
        radius = 0.5 * case.bodies[projectile_index(case)].diameter_m
        beyond = float((projectile_position(state, case)[2] - z_exit) * d[2])
        hole = through_hole_area(state, initial, case, axis_xy)
        shut = plate_closure(state, case, axis_xy)
        out.update({
            "plate_thickness_mm": plate.size_m[2] * 1e3,
            "shot_line_xy_mm": [axis_xy[0] * 1e3, axis_xy[1] * 1e3],
            "projectile_diameter_mm": case.bodies[projectile_index(case)].diameter_m * 1e3,
            "v_in_km_s": v_in * 1e-3, "v_out_km_s": v_out * 1e-3,
            # through = the whole projectile beyond the exit face and still moving on; whether
            # the hole stays open is the separate measure below (0 = closed behind it)
            "perforated": bool(beyond > radius and v_out > 0.0),
            "hole_diameter_mm": output.equivalent_diameter(hole) * 1e3,
            "hole_diameter_entry_mm": output.equivalent_diameter(
                through_hole_area(state, initial, case, axis_xy, "entry")) * 1e3,
            "hole_diameter_exit_mm": output.equivalent_diameter(
                through_hole_area(state, initial, case, axis_xy, "exit")) * 1e3,
            "exit_melt_zone_diameter_mm": melt_zone_diameter(state, initial, case,
                                                             axis_xy) * 1e3,
            "entry_melt_zone_diameter_mm": melt_zone_diameter(state, initial, case, axis_xy,
                                                              "entry") * 1e3,
            "max_temperature_K": float(state.T[state.body == k].max()),
            "projectile_beyond_exit_face_mm": beyond * 1e3,
            # the hole at the end of the run (sph_impact/closure.py): healed = no open path
            "healed": shut.healed,
            "throat_radius_final_mm": shut.throat_radius_m * 1e3,
            "open_area_final_mm2": shut.line_of_sight_area_m2 * 1e6,
            "plate_debris_particles": shut.debris_particles,
            "plate_mass_lost_mg": plate_mass_lost_kg(state, initial, case) * 1e6,
        })
    if case.analysis == "taylor":
        # The bar's own extent (top layer to bottom layer, plus a particle spacing for the
        # half layers outside them), not its top above the wall: it lifts off on the rebound
        # (at 130 m/s, D/8: by 0.064 mm at 80 us, which read as +0.3 % on Lf). The foot: the
        # bottom layer's outermost particle plus the gap between the outermost particle and
        # the surface of the bar as built (its lattice inside the cylinder of diameter D0),
        # so that the undeformed bar measures D0; half a spacing instead read 8.11 mm for
        # 7.62 at D/8 (+6.4 %).
        extent0, r0 = _extent_and_foot_radius(initial, state.walls[0], axis_xy)
        extent, r = _extent_and_foot_radius(state, state.walls[0], axis_xy)
        edge = 0.5 * case.bodies[0].diameter_m - r0
        out.update({
            "initial_length_mm": (extent0 + state.dx) * 1e3,
            "final_length_mm": (extent + state.dx) * 1e3,
            "foot_diameter_mm": 2.0 * (r + edge) * 1e3,
            "bar_velocity_m_s": float(np.mean(velocity_at_step(state)[:, 2])),
        })
    return out
