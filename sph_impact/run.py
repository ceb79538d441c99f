"""The driver: build or resume, step to the end time with checkpoints, fault checks and a
progress bar, then measure and write the results.

Faults (NaN/inf, non-positive density, runaway energy, a particle outside the domain) stop the
run with one line naming step, time, particle and quantity, after the failing state has been
written to DIR/fault_checkpoint.npz. Checkpoints (DIR/checkpoint.npz) are written every
``numerics.checkpoint_every`` steps; the step after a checkpoint always rebuilds the neighbour
lists, so that a resumed run repeats the uninterrupted one operation for operation (the same
number of threads assumed: each particle's sums run in a fixed order, so results do not depend
on the thread schedule).
"""

from __future__ import annotations

import hashlib
import math
from pathlib import Path

import numpy as np

from material.fileio import InputError
from sph_impact import analysis, output
from sph_impact.bodies import build_state
from sph_impact.case import ImpactCase
from sph_impact.integrator import time_step
from sph_impact.state import State, from_arrays, to_arrays
from sph_impact.step import initialize, step

HISTORY = ["time_us", "projectile_velocity_km_s", "kinetic_J", "internal_J", "plastic_work_J",
           "friction_heat_J", "contact_J", "boundary_work_J", "balance_error_percent",
           "open_hole_area_mm2"]


class SimulationFaultError(RuntimeError):
    """The run was stopped: the message names step, time, particle and quantity."""


def fingerprint(case: ImpactCase) -> str:
    """Identity of a case for resuming; the end time may change (a run can be extended)."""
    import dataclasses

    return hashlib.sha256(repr(dataclasses.replace(case, end_time_s=0.0, source="")).encode()
                          ).hexdigest()[:16]


def _domain(case: ImpactCase, state: State) -> np.ndarray:
    """Box no particle may leave: the bodies' box widened by what they can travel."""
    pts = [state.x] if state.n else []
    if state.sphere is not None:
        pts.append(state.sphere.center[None, :])
    pts = np.concatenate(pts)
    speed = max(np.linalg.norm(b.velocity_m_s) for b in case.bodies)
    margin = 2.0 * speed * case.end_time_s + 0.5 * float(np.max(np.ptp(pts, axis=0))) \
        + 10.0 * case.spacing_m
    return np.stack([pts.min(axis=0) - margin, pts.max(axis=0) + margin])


def _fault(state: State, out_dir: Path, meta: dict, message: str) -> None:
    _save(out_dir / "fault_checkpoint.npz", state, meta)
    raise SimulationFaultError(f"step {state.step}, t = {state.t * 1e6:.6g} us: {message} "
                          f"(state written to {out_dir / 'fault_checkpoint.npz'})")


def check(state: State, out_dir: Path, meta: dict, balance_percent: float, limit: float
          ) -> None:
    for name in ("x", "v", "rho", "e", "p", "s"):
        arr = getattr(state, name).reshape(state.n, -1)
        bad = np.flatnonzero(~np.all(np.isfinite(arr), axis=1))
        if bad.size:
            k = bad[0]
            _fault(state, out_dir, meta, f"particle {state.pid[k]}: {name} is not finite "
                   f"({arr[k].tolist()})")
    bad = np.flatnonzero(state.rho <= 0)
    if bad.size:
        k = bad[0]
        _fault(state, out_dir, meta, f"particle {state.pid[k]}: density {state.rho[k]} <= 0")
    lo, hi = meta["domain"]
    bad = np.flatnonzero(np.any((state.x < lo) | (state.x > hi), axis=1))
    if bad.size:
        k = bad[0]
        _fault(state, out_dir, meta, f"particle {state.pid[k]}: position "
               f"{(state.x[k] * 1e3).round(4).tolist()} mm left the domain "
               f"{(lo * 1e3).round(3).tolist()}..{(hi * 1e3).round(3).tolist()} mm")
    if not math.isfinite(balance_percent) or abs(balance_percent) > limit:
        _fault(state, out_dir, meta, f"total energy: runaway, balance error "
               f"{balance_percent:.3g} % exceeds {limit:g} %")


def _save(path: Path, state: State, meta: dict) -> None:
    import io

    arrays = to_arrays(state)
    arrays["history"] = np.array(meta["history"], float).reshape(-1, len(HISTORY))
    arrays["meta"] = np.array([meta["e0"], meta["frame"]])
    arrays["domain"] = meta["domain"]
    arrays["fingerprint"] = np.array(meta["fingerprint"])
    buf = io.BytesIO()
    np.savez(buf, **arrays)
    output.atomic_write_bytes(path, buf.getvalue())


def _load(path: Path) -> tuple[State, dict]:
    with np.load(path) as f:
        arrays = {k: f[k] for k in f.files}
    meta = {"history": [list(r) for r in arrays["history"]], "e0": float(arrays["meta"][0]),
            "frame": int(arrays["meta"][1]), "domain": arrays["domain"],
            "fingerprint": str(arrays["fingerprint"])}
    return from_arrays(arrays), meta


def _axis_xy(case: ImpactCase) -> tuple[float, float]:
    for b in case.bodies:
        if b.kind in ("rigid_sphere", "sphere") or case.analysis == "taylor":
            return b.center_m[0], b.center_m[1]
    return case.bodies[0].center_m[0], case.bodies[0].center_m[1]


def run_case(case: ImpactCase, out_dir: Path, progress: bool = True, resume: bool = False
             ) -> dict:
    """Run a case; write DIR/result.json, history.csv, frames (VTU, PNG); return the result.

    resume: continue from DIR/checkpoint.npz (an error if it is of another case)."""
    from tqdm import tqdm

    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    ckpt = out_dir / "checkpoint.npz"
    fp = fingerprint(case)
    if resume and ckpt.exists():
        state, meta = _load(ckpt)
        if meta["fingerprint"] != fp:
            raise InputError(f"checkpoint is of another case than {case.source}",
                             file=str(ckpt))
        initial = build_state(case)  # the reference state of the measurements
    else:
        state = build_state(case)
        initial = None
        initialize(state)
        meta = {"history": [], "e0": analysis.total_energy_J(analysis.energies(state)),
                "frame": 0,
                "domain": _domain(case, state), "fingerprint": fp}
    if initial is None:
        from sph_impact.state import copy

        initial = copy(state)
    nc = case.numerics
    end = case.end_time_s
    frame_times = np.linspace(0.0, end, max(nc.frames, 2))
    axis_xy = _axis_xy(case)
    bar = tqdm(total=round(end * 1e6, 6), initial=round(state.t * 1e6, 6), unit="us",
               disable=not progress, desc=case.name,
               bar_format="{desc}: {percentage:3.0f}%|{bar}| {n:.3f}/{total:.3f} us "
                          "[{elapsed}<{remaining}]{postfix}")

    def frame_due() -> bool:
        return meta["frame"] < len(frame_times) and state.t >= frame_times[meta["frame"]] - 1e-15

    try:
        if state.step == 0 and frame_due():
            _frame(out_dir, state, case, meta, axis_xy)
        while state.t < end * (1 - 1e-12):
            dt = min(time_step(state, state.omega_contact), end - state.t)
            step(state, dt)
            bar.update(dt * 1e6)
            en = analysis.energies(state)
            balance = analysis.balance_percent(en, meta["e0"])
            check(state, out_dir, meta, balance, nc.max_energy_error_percent)
            if state.step % nc.history_every == 0 or state.t >= end * (1 - 1e-12):
                meta["history"].append(_history_row(state, initial, case, en, balance, axis_xy))
            if frame_due():
                _frame(out_dir, state, case, meta, axis_xy)
            if state.step % nc.checkpoint_every == 0:
                _save(ckpt, state, meta)
                state.scratch["force_rebuild"] = True
            if progress and state.step % 20 == 0:
                bar.set_postfix_str(f"step {state.step}, dt {dt * 1e9:.3g} ns")
    finally:
        bar.close()
    result = analysis.result(case, state, initial, meta, axis_xy)
    output.write_csv(out_dir / "history.csv", HISTORY, meta["history"])
    output.write_json(out_dir / "result.json", result)
    _save(ckpt, state, meta)
    return result


def _history_row(state: State, initial: State, case: ImpactCase, en: dict, balance: float,
                 axis_xy: tuple[float, float]) -> list[float]:

    v_proj = analysis.projectile_velocity(state, case)
    area = analysis.through_hole_area(state, initial, case, axis_xy) \
        if case.analysis == "impact" else 0.0
    return [state.t * 1e6, v_proj * 1e-3, en["kinetic_J"], en["internal_J"],
            en["plastic_work_J"], en["friction_heat_J"], en["contact_J"],
            en["boundary_work_J"], balance, area * 1e6]


def _frame(out_dir: Path, state: State, case: ImpactCase, meta: dict,
           axis_xy: tuple[float, float]) -> None:
    k = meta["frame"]
    output.write_vtu(out_dir / f"particles_{k:03d}.vtu", state)
    melt = max(b.material.johnson_cook.theta_melt_K for b in case.bodies
               if b.kind != "rigid_sphere")
    t_top = min(float(state.T.max()), 1.2 * melt) if state.n else None  # melt visible
    output.section_png(out_dir / f"section_{k:03d}.png", state, case.name, axis_xy, t_top)
    meta["frame"] = k + 1
