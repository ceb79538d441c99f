"""Why a finished impact run's hole is open or closed: the numbers that decide it, read from
the run's directory (checkpoint.npz, result.json, closure.csv).

The rim is the plate's held particles (:func:`sph_impact.closure.held_by_plate`) within
``RIM_SPACINGS`` dx outside the hole's wall, the wall at the final throat radius plus the
leak test's seal (or at the projectile's radius when the hole reads closed). Over the rim:

- **spring-back**: the elastic strain it still holds, von Mises stress over E(T), times the
  throat radius: how far the rim would move inwards if all of it were given back (a
  bound: elastic recovery is the mechanism of puncture healing in ionomers, and it can close
  no more than this);
- **melt**: the fraction at or above theta_melt, where the Johnson–Cook flow stress is zero
  (1 - theta_hat^m = 0): such material carries no deviatoric stress, so it stores no elastic
  strain to pull the hole shut, and it flows only as momentum carries it;
- **motion**: the mean inward radial speed: near zero, closure has stalled; inward, it was
  still closing when the run ended;
- **mass**: the plate's mass lost against the mass a plug of the throat's size would take.
"""

from __future__ import annotations

import json
import math
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from material import layout
from material.elasticity import youngs_modulus
from material.fileio import InputError
from sph_impact import closure
from sph_impact.run import CLOSURE, load_checkpoint
from sph_impact.state import State, velocity_at_step

RIM_SPACINGS = 2.0
STALLED_M_S = 1.0  # a rim moving inwards slower than this has stopped closing the hole
SPRING_BACK_SMALL = 0.1  # a spring-back below this fraction of the throat radius cannot close it


@dataclass(frozen=True)
class Explanation:
    healed: bool
    throat_radius_mm: float
    smallest_throat_mm: float
    smallest_throat_at_us: float
    rim_particles: int
    rim_molten_fraction: float
    rim_mean_temperature_K: float
    rim_max_temperature_K: float  # the hottest particle of the hole's wall
    rim_von_mises_MPa: float  # mean
    spring_back_mm: float
    inward_speed_m_s: float  # mean over the rim, positive inwards
    plate_mass_lost_mg: float
    plug_mass_mg: float  # rho pi r_throat^2 t
    causes: tuple[str, ...]


def _load(run_dir: Path) -> tuple[State, dict, np.ndarray]:
    try:
        result = json.loads((run_dir / "result.json").read_text())
        state, meta = load_checkpoint(run_dir / "checkpoint.npz")
        rows = np.array(meta["closure"], float).reshape(-1, len(CLOSURE))
    except (OSError, KeyError, ValueError) as exc:
        raise InputError(f"{run_dir}: expected a finished impact run (result.json, "
                         f"checkpoint.npz with its closure history): {exc}") from None
    if "healed" not in result or "plate_thickness_mm" not in result:
        raise InputError(f"{run_dir}: result.json is not an impact run's (no 'healed')")
    return state, result, rows


def explain(run_dir: str | Path) -> Explanation:
    """The rim's numbers and the causes they name (module docstring)."""
    run_dir = Path(run_dir)
    state, result, rows = _load(run_dir)
    plate_thickness_mm = result["plate_thickness_mm"]
    projectile_radius_mm = 0.5 * result["projectile_diameter_mm"]
    dx = state.dx
    plate = np.flatnonzero(state.body == 0)  # the plate is body 0 of the paper's tests
    held = plate[closure.held_by_plate(state.x[plate], dx, state.hold[plate].any(axis=1))]
    throat = result["throat_radius_final_mm"] * 1e-3
    wall = throat + closure.SEAL * dx if result["healed"] is False else projectile_radius_mm * 1e-3
    xy = state.x[held, :2]
    r = np.hypot(xy[:, 0], xy[:, 1])
    rim = held[r < wall + RIM_SPACINGS * dx]
    p = state.materials[state.mat[rim]]
    s = state.stress_deviator[rim]
    vm = np.sqrt(1.5 * np.einsum("nij,nij->n", s, s))
    E = np.array([youngs_modulus(pk, T) for pk, T in zip(p, state.T[rim], strict=True)])
    molten = state.T[rim] >= p[:, layout.THETA_MELT]
    radial = state.x[rim, :2] / np.maximum(np.hypot(*state.x[rim, :2].T), 1e-12)[:, None]
    inward = -np.sum(velocity_at_step(state)[rim, :2] * radial, axis=1)
    spring = float(np.mean(vm / E)) * throat if rim.size else 0.0
    rho = float(np.mean(p[:, layout.RHO])) if rim.size else math.nan
    plug = rho * math.pi * throat**2 * plate_thickness_mm * 1e-3
    t, opened, width = rows[:, 0], rows[:, 1] > 0, rows[:, 2]
    after = t >= (result.get("passed_us") or 0.0)
    k = int(np.argmin(np.where(after, width, np.inf))) if after.any() else 0
    e = Explanation(
        healed=bool(result["healed"]), throat_radius_mm=throat * 1e3,
        smallest_throat_mm=float(width[k]) if rows.size else math.nan,
        smallest_throat_at_us=float(t[k]) if rows.size else math.nan,
        rim_particles=int(rim.size), rim_molten_fraction=float(np.mean(molten)),
        rim_mean_temperature_K=float(np.mean(state.T[rim])),
        rim_max_temperature_K=float(np.max(state.T[rim])) if rim.size else math.nan,
        rim_von_mises_MPa=float(np.mean(vm)) * 1e-6, spring_back_mm=spring * 1e3,
        inward_speed_m_s=float(np.mean(inward)),
        plate_mass_lost_mg=float(result.get("plate_mass_lost_mg", math.nan)),
        plug_mass_mg=plug * 1e6, causes=())
    return with_causes(e, bool(np.any(~opened[after])) and not e.healed,
                       result.get("closure_time_us"))


def with_causes(e: Explanation, closed_then_reopened: bool,
                closure_time_us: float | None = None) -> Explanation:
    """The explanation with the causes its numbers name (module docstring)."""
    causes = []
    if e.healed:
        since = "" if closure_time_us is None else f" from {closure_time_us:.1f} µs on"
        causes.append(f"closed: no open path through the plate{since} to the end")
    else:
        causes.append(f"open: throat radius {e.throat_radius_mm:.3f} mm at the end; smallest "
                      f"reading {e.smallest_throat_mm:.3f} mm at {e.smallest_throat_at_us:.1f} "
                      f"µs" + ("; it read closed at times and reopened" if closed_then_reopened
                              else ""))
        share = e.spring_back_mm / e.throat_radius_mm if e.throat_radius_mm > 0 else 0.0
        verdict = ": elastic recovery cannot close it" if share < SPRING_BACK_SMALL else ""
        causes.append(f"the rim's stored elastic strain could give back {e.spring_back_mm:.4f} "
                      f"mm, {100 * share:.1f} % of the throat radius{verdict}")
        if e.rim_molten_fraction > 0:
            causes.append(f"{100 * e.rim_molten_fraction:.0f} % of the rim is at or above "
                          f"theta_melt, where the Johnson–Cook flow stress is zero: it holds "
                          f"no deviatoric stress to pull the hole shut (rim mean von Mises "
                          f"{e.rim_von_mises_MPa:.2f} MPa)")
        v = e.inward_speed_m_s
        if abs(v) < STALLED_M_S:
            causes.append(f"closure has stalled: the rim moves inwards at {v:.2f} m/s")
        elif v > 0:
            causes.append(f"the rim still moves inwards at {v:.1f} m/s: the run ended before "
                          f"the hole settled")
        else:
            causes.append(f"the rim moves outwards at {-v:.1f} m/s: the hole is opening again "
                          f"when the run ends")
        causes.append(f"the plate lost {e.plate_mass_lost_mg:.2f} mg; a plug filling the "
                      f"throat would take {e.plug_mass_mg:.2f} mg")
    if e.healed:
        causes.append(f"the plate lost {e.plate_mass_lost_mg:.2f} mg")
    return Explanation(**{**asdict(e), "causes": tuple(causes)})


def markdown(e: Explanation, run_dir: str | Path) -> str:
    rows = [f"# Why the hole of {run_dir} is {'closed' if e.healed else 'open'}", ""]
    rows += [f"- {c}" for c in e.causes]
    rows += ["", "| quantity | value |", "|---|---:|"]
    for key, value in asdict(e).items():
        if key != "causes":
            rows.append(f"| {key} | {value:.4g} |" if isinstance(value, float)
                        else f"| {key} | {value} |")
    return "\n".join(rows) + "\n"
