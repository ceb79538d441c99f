"""What has left the plate for good: found, then taken out of the run.

After perforation the projectile and the debris set the time step (h / (c + |v|) of fast hot
particles, and the contact's penalty frequency), while the plate's hole evolves for tens to
hundreds of microseconds. Once they cannot reach the plate they are taken out:

- **Pieces.** Particles of the plate closer than ``closure.LINK`` dx are one piece; a piece
  that holds a clamped particle of its edges (or reaches its edges, for a plate without
  clamps) is the plate (:func:`sph_impact.closure.held_by_plate`, :func:`closure.anchors`).
  The rest of the plate, and every particle of the other bodies, is cut into free pieces the
  same way.
- **Departed.** A free piece has departed when every particle of it lies beyond the plate's
  z-range (its held particles') by more than ``GAP`` kernel supports (it exerts no force on
  the plate), and its centre of mass moves away from the plate along z faster than any plate
  particle moves that way: no force acts on a free piece's centre of mass, so the gap only
  grows. Its particles are removed (:func:`sph_impact.state.remove`), their energy, mass and
  momentum booked in the removed accounts so that the balances close.
- **The rigid sphere** has departed on the same rule, with its radius and the contact radius
  added to the gap; its contact is then switched off (:func:`sph_impact.state.retire_sphere`):
  it flies on, its kinetic energy kept, and the contact stops limiting the time step.

- **Vapour.** With a material that vaporizes (material/thermal.py: an enthalpy of
  vaporization over a temperature range), a particle past the end of its range has taken up
  the whole enthalpy and is gas: it is removed at the same checks, before the pieces are
  found, its mass booked as vaporized too. Gas exerts no stress in this model (its pressure
  while it expands is left out), so it is taken out rather than run on as a fluid.

Otherwise the plate's own particles are never removed, however hot or fast.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from material import layout
from sph_impact import closure
from sph_impact.kernels import SUPPORT
from sph_impact.state import State, remove, retire_sphere, velocity_at_step

GAP = 2.0  # kernel supports (2h each) between a departed piece and the plate's z-range


@dataclass(frozen=True)
class Departure:
    """What one call took out: particles and their mass [kg] (vapour included), the vapour
    alone, and whether the sphere's contact ended."""

    particles: int
    mass_kg: float
    sphere: bool
    vapour_particles: int = 0
    vapour_mass_kg: float = 0.0


def vaporized(state: State) -> np.ndarray:
    """Mask of the particles at or past the end of their material's vaporization range (none
    for a material without one)."""
    p = state.materials[state.mat]
    return (p[:, layout.VAP_LATENT] > 0.0) & (state.T >= p[:, layout.VAP_END])


def departed(state: State, plate: int, plate_center_xy: tuple[float, float],
             plate_half_width: float) -> tuple[np.ndarray, bool]:
    """Mask of the particles that have departed, and whether the rigid sphere has."""
    gone = np.zeros(state.n, bool)
    in_plate = state.body == plate
    held = np.zeros(state.n, bool)
    x = state.x[in_plate]
    held[in_plate] = closure.held_by_plate(
        x, state.dx, closure.anchors(x, state.hold[in_plate], plate_center_xy,
                                     plate_half_width, state.dx))
    if not held.any():
        return gone, False
    v = velocity_at_step(state)
    z_lo, z_hi = state.x[held, 2].min(), state.x[held, 2].max()
    vz_down = max(0.0, -float(v[held, 2].min()))  # fastest plate motion towards -z
    vz_up = max(0.0, float(v[held, 2].max()))
    clear = GAP * SUPPORT * state.h
    free = np.flatnonzero(~held)
    if free.size:
        piece = closure.pieces(state.x[free], state.dx)
        order = np.argsort(piece, kind="stable")
        starts = np.flatnonzero(np.diff(piece[order], prepend=-1))
        for members in np.split(free[order], starts[1:]):
            z = state.x[members, 2]
            m = state.m[members]
            vz = float(m @ v[members, 2]) / float(m.sum())
            below = z.max() < z_lo - clear and vz < -vz_down
            above = z.min() > z_hi + clear and vz > vz_up
            if below or above:
                gone[members] = True
    sp = state.sphere
    sphere_gone = False
    if sp is not None and sp.active:
        reach = sp.radius + state.r_contact + clear
        vz = float(sp.velocity[2])
        sphere_gone = bool((sp.center[2] < z_lo - reach and vz < -vz_down)
                           or (sp.center[2] > z_hi + reach and vz > vz_up))
    return gone, sphere_gone


def remove_departed(state: State, plate: int, plate_center_xy: tuple[float, float],
                    plate_half_width: float) -> Departure:
    """Take the vapour out, then find what has departed and take it out too (see the
    module's rules)."""
    vapour = vaporized(state)
    vapour_mass = float(state.m[vapour].sum())
    remove(state, vapour)
    gone, sphere_gone = departed(state, plate, plate_center_xy, plate_half_width)
    mass = float(state.m[gone].sum())
    remove(state, gone)
    if sphere_gone:
        retire_sphere(state)
    n_vapour = int(vapour.sum())
    return Departure(int(gone.sum()) + n_vapour, mass + vapour_mass, sphere_gone, n_vapour,
                     vapour_mass)
