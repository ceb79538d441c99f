"""The particle state: a struct of numpy arrays, plus the rigid sphere and run counters.

Vectors are (n, 3), tensors (n, 3, 3); SI units. Velocities live at half steps (leapfrog):
after a step, ``v`` is v^{n+1/2} and ``a`` is a^{n+1}; :func:`velocity_at_step` gives v^{n+1}.
Particles are reordered by cell from time to time (:mod:`sph_impact.neighbours`); ``pid``
follows them so outputs can name a particle by its original index.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

import numpy as np

from sph_impact import numerics as nm

# Fields that belong to particles and are permuted together when particles are sorted.
PARTICLE_FIELDS = (
    "x", "v", "a", "v_hold", "hold", "x_ref", "m", "rho", "e", "e_th", "eps_p", "w_p", "p",
    "cs", "T", "s", "R", "mat", "body", "pid", "k_contact", "mu_max", "av_switch", "B",
    "s_net",
)
# Fields a checkpoint may lack (written by a build without them), with their initial value:
# the network's conformation I and stress 0, what a material without a network keeps.
OPTIONAL_FIELDS = {"B": lambda n: np.tile(np.eye(3), (n, 1, 1)),
                   "s_net": lambda n: np.zeros((n, 3, 3))}
# Columns of State.removed_by_body: what was taken out of a body, summed over its particles
# at the time each was taken out: mass m, momentum m v, first moment m x, and m v t, so that
# its ballistic first moment at time t is  m x + m v t - m v t_out  (analysis.py).
REMOVED_COLUMNS = ("m", "mv_x", "mv_y", "mv_z", "mx_x", "mx_y", "mx_z", "mvt_x", "mvt_y",
                   "mvt_z")
REMOVED_WIDTH = len(REMOVED_COLUMNS)


@dataclass
class RigidSphere:
    """Rigid projectile: translates only along ``axis`` when ``axis`` is non-zero."""

    center: np.ndarray  # (3,) m
    velocity: np.ndarray  # (3,) m/s, at half steps like the particles
    accel: np.ndarray  # (3,) m/s^2
    radius: float
    mass: float
    axis: np.ndarray  # (3,) unit vector of the allowed motion, zeros = free translation
    active: bool = True


@dataclass
class State:
    # particle fields
    x: np.ndarray
    v: np.ndarray
    a: np.ndarray
    v_hold: np.ndarray  # prescribed velocity of held components
    hold: np.ndarray  # (n, 3) bool: component held at v_hold (encastre, rollers, piston)
    x_ref: np.ndarray  # positions at the last neighbour build (Verlet skin)
    m: np.ndarray
    rho: np.ndarray
    e: np.ndarray  # total specific internal energy [J/kg], the EOS energy
    e_th: np.ndarray  # dissipated heat per mass [J/kg]: temperature comes from it
    eps_p: np.ndarray
    w_p: np.ndarray  # plastic work per mass [J/kg]
    p: np.ndarray  # pressure [Pa]
    cs: np.ndarray  # longitudinal sound speed sqrt(c_eos^2 + 4G/3rho) [m/s]
    T: np.ndarray  # temperature [K]
    s: np.ndarray  # deviatoric Cauchy stress of the Johnson–Cook branch [Pa]
    R: np.ndarray  # Monaghan artificial stress / rho^2 [Pa m^6/kg^2]
    mat: np.ndarray  # int32 row of ``materials``
    body: np.ndarray  # int32 index of the body in the case
    pid: np.ndarray  # int64 original particle index
    k_contact: np.ndarray  # penalty stiffness of the particle against rigid surfaces [N/m]
    mu_max: np.ndarray  # largest viscous mu_ij of the particle (time step limit) [m/s]
    av_switch: np.ndarray  # Balsara factor in [0, 1] on the particle's artificial viscosity
    B: np.ndarray  # conformation of the transient network (material/network.py); I without
    s_net: np.ndarray  # the network's deviatoric Cauchy stress [Pa], beside s; 0 without
    # shared data
    materials: np.ndarray  # (n_materials, PACKED_SIZE)
    h: float
    dx: float
    kernel: int
    num: np.ndarray = field(default_factory=lambda: np.zeros(nm.SIZE))  # numerics slots
    walls: np.ndarray = field(default_factory=lambda: np.zeros((0, 6)))  # (point, normal) rows
    period: np.ndarray = field(default_factory=lambda: np.zeros(3))  # 0: axis not periodic
    origin: np.ndarray = field(default_factory=lambda: np.zeros(3))  # start of a periodic box
    omega_contact: float = 0.0  # highest penalty frequency sqrt(k/m) [1/s], time step limit
    sphere: RigidSphere | None = None
    # run counters and energy accounts [J]
    t: float = 0.0
    step: int = 0
    dt_prev: float = 0.0
    work_boundary: float = 0.0  # work done on the particles by held components
    heat_friction: float = 0.0
    energy_contact: float = 0.0  # penalty potential now stored
    impulse_held: np.ndarray = field(default_factory=lambda: np.zeros(3))
    impulse_contact: np.ndarray = field(default_factory=lambda: np.zeros(3))
    # what :func:`remove` took out of the run (departed debris), so that the balances still
    # close: its energy (kinetic + internal), mass and momentum
    energy_removed: float = 0.0
    mass_removed: float = 0.0
    momentum_removed: np.ndarray = field(default_factory=lambda: np.zeros(3))
    # the same per body, a row each (REMOVED_COLUMNS), so that a body taken out in part or
    # whole (a deformable projectile once through) keeps its velocity and position: nothing
    # acts on what was taken out, so it flies on at the velocity it left with
    removed_by_body: np.ndarray = field(default_factory=lambda: np.zeros((0, REMOVED_WIDTH)))
    # scratch, rebuilt every step (not part of a checkpoint)
    scratch: dict = field(default_factory=dict, repr=False)

    @property
    def n(self) -> int:
        return self.x.shape[0]

    @property
    def friction(self) -> float:
        return float(self.num[nm.FRICTION])

    @property
    def r_contact(self) -> float:
        return float(self.num[nm.R_PARTICLE])

    @property
    def stress_deviator(self) -> np.ndarray:
        """The whole deviatoric Cauchy stress, s + s_net (n, 3, 3) [Pa]."""
        return self.s + self.s_net

    def permute(self, order: np.ndarray) -> None:
        """Reorder every particle field by ``order`` (np.take along the particle axis: 4-5x
        faster than fancy indexing for the (n, 3) and (n, 3, 3) fields: 2 ms a rebuild on the
        bench case against 6)."""
        for name in PARTICLE_FIELDS:
            setattr(self, name, np.take(getattr(self, name), order, axis=0))


def remove(state: State, gone: np.ndarray) -> None:
    """Take the particles of mask ``gone`` out of the run, their energy, mass and momentum
    into the removed accounts; the next step rebuilds the neighbour lists."""
    if not gone.any():
        return
    v = velocity_at_step(state)[gone]
    m = state.m[gone]
    state.energy_removed += 0.5 * float(np.sum(m * np.sum(v * v, axis=1))) \
        + float(m @ state.e[gone])
    state.mass_removed += float(m.sum())
    state.momentum_removed = state.momentum_removed + m @ v
    body = state.body[gone]
    rows = np.zeros((max(len(state.removed_by_body), int(body.max()) + 1), REMOVED_WIDTH))
    rows[: len(state.removed_by_body)] = state.removed_by_body
    mv = m[:, None] * v
    np.add.at(rows, body, np.column_stack([m, mv, m[:, None] * state.x[gone], mv * state.t]))
    state.removed_by_body = rows
    keep = ~gone
    for name in PARTICLE_FIELDS:
        setattr(state, name, np.compress(keep, getattr(state, name), axis=0))
    sc = state.scratch
    for name in [k for k, v in sc.items() if isinstance(v, np.ndarray) and k != "nbr_buffer"]:
        del sc[name]  # in the old particle order; "offsets" would size the new lists wrongly
    sc["force_rebuild"] = True


def retire_sphere(state: State) -> None:
    """Stop the rigid sphere's contact: it flies on at its velocity (its kinetic energy stays
    in the accounts) and the contact time-step limit comes from the walls alone."""
    sp = state.sphere
    if sp is None or not sp.active:
        return
    sp.active = False
    sp.velocity = sphere_velocity_at_step(state)  # no acceleration from here on
    sp.accel = np.zeros(3)
    has_walls = state.walls.shape[0] > 0 and state.n > 0
    state.omega_contact = float(np.sqrt(np.max(state.k_contact / state.m))) if has_walls \
        else 0.0


def allocate(n: int, materials: np.ndarray, h: float, dx: float, kernel: int) -> State:
    """Zeroed state for n particles."""
    z = np.zeros
    return State(
        x=z((n, 3)), v=z((n, 3)), a=z((n, 3)), v_hold=z((n, 3)), hold=z((n, 3), np.bool_),
        x_ref=z((n, 3)), m=z(n), rho=z(n), e=z(n), e_th=z(n), eps_p=z(n), w_p=z(n), p=z(n),
        cs=z(n), T=z(n), s=z((n, 3, 3)), R=z((n, 3, 3)), mat=z(n, np.int32),
        body=z(n, np.int32), pid=np.arange(n, dtype=np.int64), k_contact=z(n), mu_max=z(n),
        av_switch=np.ones(n), B=OPTIONAL_FIELDS["B"](n), s_net=OPTIONAL_FIELDS["s_net"](n),
        materials=np.ascontiguousarray(materials), h=h, dx=dx, kernel=kernel,
    )


def velocity_at_step(state: State) -> np.ndarray:
    """v^{n+1} = v^{n+1/2} + dt/2 a^{n+1}, with held components at their prescribed value."""
    v = state.v + 0.5 * state.dt_prev * state.a
    return np.where(state.hold, state.v_hold, v)


def sphere_velocity_at_step(state: State) -> np.ndarray:
    sp = state.sphere
    return sp.velocity + 0.5 * state.dt_prev * sp.accel


def to_arrays(state: State) -> dict[str, np.ndarray]:
    """Everything a checkpoint needs, as named arrays."""
    out = {name: getattr(state, name) for name in PARTICLE_FIELDS}
    out["materials"] = state.materials
    out["num"] = state.num
    out["walls"] = state.walls
    out["periodic"] = np.stack([state.period, state.origin])
    scalars = np.array([state.h, state.dx, state.kernel, state.t, state.step, state.dt_prev,
                        state.work_boundary, state.heat_friction, state.energy_contact,
                        state.omega_contact, state.energy_removed, state.mass_removed])
    out["scalars"] = scalars
    out["impulse_held"] = state.impulse_held
    out["impulse_contact"] = state.impulse_contact
    out["momentum_removed"] = state.momentum_removed
    out["removed_by_body"] = state.removed_by_body
    if state.sphere is not None:
        sp = state.sphere
        out["sphere_vectors"] = np.stack([sp.center, sp.velocity, sp.accel, sp.axis])
        out["sphere_scalars"] = np.array([sp.radius, sp.mass, float(sp.active)])
    return out


def from_arrays(arrays: dict[str, np.ndarray]) -> State:
    """Inverse of :func:`to_arrays`."""
    sc = arrays["scalars"]
    n = len(arrays["x"])
    fields = {name: np.array(arrays[name]) if name in arrays else OPTIONAL_FIELDS[name](n)
              for name in PARTICLE_FIELDS}
    state = State(**fields, materials=np.array(arrays["materials"]), h=float(sc[0]),
                  dx=float(sc[1]), kernel=int(sc[2]), num=np.array(arrays["num"]),
                  walls=np.array(arrays["walls"]), omega_contact=float(sc[9]),
                  period=np.array(arrays["periodic"][0]),
                  origin=np.array(arrays["periodic"][1]))
    state.t, state.step, state.dt_prev = float(sc[3]), int(sc[4]), float(sc[5])
    state.work_boundary, state.heat_friction, state.energy_contact = (float(v) for v in sc[6:9])
    state.impulse_held = np.array(arrays["impulse_held"])
    state.impulse_contact = np.array(arrays["impulse_contact"])
    state.energy_removed, state.mass_removed = float(sc[10]), float(sc[11])
    state.momentum_removed = np.array(arrays["momentum_removed"])
    if "removed_by_body" in arrays:  # a checkpoint without it: nothing taken out per body
        state.removed_by_body = np.array(arrays["removed_by_body"]).reshape(-1, REMOVED_WIDTH)
    if "sphere_vectors" in arrays:
        vec, ss = arrays["sphere_vectors"], arrays["sphere_scalars"]
        state.sphere = RigidSphere(center=vec[0].copy(), velocity=vec[1].copy(),
                                   accel=vec[2].copy(), axis=vec[3].copy(),
                                   radius=float(ss[0]), mass=float(ss[1]),
                                   active=bool(ss[2]))
    return state


def copy(state: State) -> State:
    """A deep copy (scratch dropped)."""
    out = from_arrays({k: np.array(v) for k, v in to_arrays(state).items()})
    return dataclasses.replace(out, scratch={})
