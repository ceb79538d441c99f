"""The driver: build or resume, step to the end time with checkpoints, fault checks and a
progress bar, then measure and write the results.

Faults (NaN/inf, non-positive density, runaway energy, a particle outside the domain) stop the
run with one line naming step, time, particle and quantity, after the failing state has been
written to DIR/fault_checkpoint.npz. Checkpoints (DIR/checkpoint.npz) are written every
``numerics.checkpoint_every`` steps; the step after such a checkpoint always rebuilds the
neighbour lists, so that a run resumed from it repeats the uninterrupted one operation for
operation (the same number of threads assumed: each particle's sums run in a fixed order, so
results do not depend on the thread schedule). Between them a checkpoint is also written every
``numerics.checkpoint_every_s`` wall seconds, so that a killed long run loses minutes; it
forces no rebuild (the run must not depend on the wall clock), so a run resumed from one
sorts its particles earlier than the uninterrupted run and departs from it at round-off.
"""

from __future__ import annotations

import hashlib
import math
import time
from pathlib import Path

import numpy as np

from material.fileio import InputError
from material.progress import progress_bar
from sph_impact import analysis, closure, departure, output
from sph_impact.bodies import build_state
from sph_impact.case import ImpactCase
from sph_impact.integrator import time_step
from sph_impact.state import State, from_arrays, to_arrays
from sph_impact.step import initialize, step

HISTORY = ["time_us", "projectile_velocity_km_s", "kinetic_J", "internal_J", "plastic_work_J",
           "friction_heat_J", "contact_J", "boundary_work_J", "balance_error_percent",
           "open_hole_area_mm2"]
CLOSURE = ["time_us", "open_path", "throat_radius_mm", "open_area_mm2", "plate_debris_particles",
           "removed_particles"]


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
    for name in ("x", "v", "rho", "e", "p", "s", "s_net"):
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
    arrays["closure"] = np.array(meta["closure"], float).reshape(-1, len(CLOSURE))
    arrays["long_run"] = np.array([meta["removed"], meta["passed_us"], meta["next_closure_us"],
                                   meta["next_departure_us"], meta["vaporized_kg"]], float)
    arrays["meta"] = np.array([meta["e0"], meta["frame"]])
    arrays["domain"] = meta["domain"]
    arrays["fingerprint"] = np.array(meta["fingerprint"])
    arrays["stop"] = np.array(meta["stop"] or "")
    buf = io.BytesIO()
    np.savez(buf, **arrays)
    output.atomic_write_bytes(path, buf.getvalue())


def load_checkpoint(path: Path) -> tuple[State, dict]:
    """A checkpoint's state and its run record (history, closure history, stop, accounts)."""
    with np.load(path) as f:
        arrays = {k: f[k] for k in f.files}
    meta = {"history": [list(r) for r in arrays["history"]], "e0": float(arrays["meta"][0]),
            "frame": int(arrays["meta"][1]), "domain": arrays["domain"],
            "fingerprint": str(arrays["fingerprint"]),
            "closure": [list(r) for r in arrays["closure"]],
            "stop": str(arrays["stop"]) or None}
    removed, passed, next_closure, next_departure, *vaporized = arrays["long_run"]
    meta.update(removed=int(removed), passed_us=float(passed),
                next_closure_us=float(next_closure), next_departure_us=float(next_departure),
                vaporized_kg=float(vaporized[0]) if vaporized else 0.0)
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
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    ckpt = out_dir / "checkpoint.npz"
    fp = fingerprint(case)
    if resume and ckpt.exists():
        state, meta = load_checkpoint(ckpt)
        if meta["fingerprint"] != fp:
            raise InputError(f"checkpoint is of another case than {case.source}",
                             file=str(ckpt))
        initial = build_state(case)  # the reference state of the measurements
    else:
        state = build_state(case)
        initial = None
        initialize(state)
        meta = {"history": [], "e0": analysis.total_energy_J(analysis.energies(state)),
                "frame": 0, "domain": _domain(case, state), "fingerprint": fp,
                "closure": [], "removed": 0, "passed_us": math.nan, "next_closure_us": 0.0,
                "next_departure_us": 0.0, "vaporized_kg": 0.0, "stop": None}
    if initial is None:
        from sph_impact.state import copy

        initial = copy(state)
    nc = case.numerics
    end = case.end_time_s
    frame_times = np.linspace(0.0, end, max(nc.frames, 2))
    if nc.frame_every_us > 0:
        every = np.append(np.arange(0.0, end, nc.frame_every_us * 1e-6), end)
        frame_times = every if every.size > frame_times.size else frame_times
    axis_xy = _axis_xy(case)
    bar = progress_bar(round(end * 1e6, 6), case.name, "us", round(state.t * 1e6, 6),
                       disable=not progress,
                       bar_format="{desc}: {percentage:3.0f}%|{bar}| {n:.3f}/{total:.3f} us "
                                  "[{elapsed}<{remaining}]{postfix}")

    def frame_due() -> bool:
        return meta["frame"] < len(frame_times) and state.t >= frame_times[meta["frame"]] - 1e-15

    saved_at = time.monotonic()
    try:
        if state.step == 0 and frame_due():
            _frame(out_dir, state, case, meta, axis_xy)
        while state.t < end * (1 - 1e-12) and meta["stop"] is None:
            dt = min(time_step(state, state.omega_contact), end - state.t)
            step(state, dt)
            bar.update(dt * 1e6)
            if case.analysis == "impact":
                _long_run(state, case, meta, axis_xy)
            en = analysis.energies(state)
            balance = analysis.balance_percent(en, meta["e0"])
            check(state, out_dir, meta, balance, nc.max_energy_error_percent)
            last = state.t >= end * (1 - 1e-12) or meta["stop"] is not None
            if state.step % nc.history_every == 0 or last:
                meta["history"].append(_history_row(state, initial, case, en, balance, axis_xy))
            if frame_due() or (last and meta["frame"] < len(frame_times)):
                _frame(out_dir, state, case, meta, axis_xy)
            if state.step % nc.checkpoint_every == 0:
                _save(ckpt, state, meta)
                state.scratch["force_rebuild"] = True
                saved_at = time.monotonic()
            elif time.monotonic() - saved_at >= nc.checkpoint_every_s:
                # no forced rebuild here: the run itself must not depend on the wall clock
                _save(ckpt, state, meta)
                saved_at = time.monotonic()
            if progress and state.step % 20 == 0:
                bar.set_postfix_str(f"step {state.step}, dt {dt * 1e9:.3g} ns")
    finally:
        bar.close()
    result = analysis.result(case, state, initial, meta, axis_xy)
    if case.analysis == "impact":
        result.update(_long_run_result(case, state, meta))
        output.write_csv(out_dir / "closure.csv", CLOSURE, meta["closure"])
        frames = sorted(out_dir.glob("section_*.png"))
        if len(frames) > 1:
            output.animate_gif(out_dir / "section.gif", frames)
    output.write_csv(out_dir / "history.csv", HISTORY, meta["history"])
    output.write_json(out_dir / "result.json", result)
    _save(ckpt, state, meta)
    return result


def _long_run(state: State, case: ImpactCase, meta: dict, axis_xy: tuple[float, float]
              ) -> None:
    """After a step of an impact: take out what departed, measure the hole, apply the stop
    rule (sph_impact.departure, sph_impact.closure; docs/sph.md, "Long runs")."""
    nc = case.numerics
    t_us = state.t * 1e6
    k = analysis.plate_body(case)
    plate = case.bodies[k]
    if nc.departure_every_us > 0 and t_us >= meta["next_departure_us"]:
        gone = departure.remove_departed(state, k, plate.center_m[:2],
                                         0.5 * min(plate.size_m[:2]))
        meta["removed"] += gone.particles
        meta["vaporized_kg"] += gone.vapour_mass_kg
        meta["next_departure_us"] = t_us + nc.departure_every_us
    if nc.closure_every_us <= 0 or t_us < meta["next_closure_us"]:
        return
    meta["next_closure_us"] = t_us + nc.closure_every_us
    shut = analysis.plate_closure(state, case, axis_xy)
    meta["closure"].append([t_us, float(shut.open_path), shut.throat_radius_m * 1e3,
                            shut.line_of_sight_area_m2 * 1e6, shut.debris_particles,
                            meta["removed"]])
    if math.isnan(meta["passed_us"]) and analysis.projectile_passed(state, case):
        meta["passed_us"] = t_us
    if math.isnan(meta["passed_us"]):
        return
    rows = np.array([r for r in meta["closure"] if r[0] >= meta["passed_us"]])
    meta["stop"] = closure.settled(rows[:, 0] * 1e-6, rows[:, 1] > 0, rows[:, 2], rows[:, 3],
                                   nc.settle_window_us * 1e-6, nc.settle_fraction)


def _long_run_result(case: ImpactCase, state: State, meta: dict) -> dict:
    rows = np.array(meta["closure"], float).reshape(-1, len(CLOSURE))
    after = rows[rows[:, 0] >= meta["passed_us"]] if not math.isnan(meta["passed_us"]) \
        else rows[:0]
    closed_at = closure.closure_time_s(after[:, 0] * 1e-6, after[:, 1] > 0) \
        if len(after) else None
    nc = case.numerics
    return {
        "model": case.bodies[analysis.plate_body(case)].material.name,
        "stop": meta["stop"] or "end time",
        "stop_rule": {"window_us": nc.settle_window_us, "fraction": nc.settle_fraction,
                      "closure_every_us": nc.closure_every_us},
        "passed_us": None if math.isnan(meta["passed_us"]) else meta["passed_us"],
        "closure_time_us": None if closed_at is None else closed_at * 1e6,
        "removed_particles": meta["removed"],
        "removed_mass_mg": state.mass_removed * 1e6,
        "plate_mass_vaporized_mg": meta["vaporized_kg"] * 1e6,
    }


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
    window = None
    if case.analysis == "impact":  # the plate around the hole, not the debris cloud
        plate = case.bodies[analysis.plate_body(case)]
        reach = 2.0 * case.bodies[analysis.projectile_index(case)].diameter_m
        z_top = plate.center_m[2] + 0.5 * plate.size_m[2]
        t = plate.size_m[2]
        window = (axis_xy[0] - reach, axis_xy[0] + reach, z_top - t - 0.75 * reach,
                  z_top + 0.5 * reach)
    output.section_png(out_dir / f"section_{k:03d}.png", state, case.name, axis_xy, t_top,
                       window)
    meta["frame"] = k + 1
