"""Stage 2 of the calibration: the paper's §2.4 FE tuning sequence, automated.

The paper tuned Table 3 into Table 7 by hand with Abaqus runs: "The test at 500 mm/min and
23 °C was used to determine n = 2.1, which was then validated at the same temperature but
with different strain rates of 10, 25, 65 and 180 mm/min. After that, the test at 40 °C and
10 mm/min was exploited to calibrate theta_trans. Finally, n was recalibrated [at 23 °C and
500 mm/min] ... The ultimate Johnson–Cook parameters were used for further comparison with
tests at 40 °C and 60 °C, again at 10 mm/min."

Here each tuning step is a least squares of its values on its curves with the FE dog-bone in
the loop (``fe_fit.fit_fe``: defect correction, FE runs on Dask and cached), and each
comparison is one FE run per curve at the values so far. Three decisions, each because the
paper's words alone do not recover its own Table 7 from FE data (measured with the stand-in
of tests/test_stage2.py and on data/reference):

- B is tuned together with n. B and n are 98 % correlated on these curves (fe_fit's test);
  holding B at its stage-1 value while n moves leaves the curve's level wrong, and Table 7's
  B differs from Table 3's by 0.02 % only because the paper's stage 1 curves were true ones.
- m is tuned with theta_trans, on the 40 °C and the 60 °C curve at 10 mm/min: the two only
  act together through (1 - theta_hat^m), and Table 7's m (0.4835) is not Table 3's (0.3913),
  so the paper changed it too. The 60 °C comparison is then in sample.
- Before those, A and C are retuned with the FE model on the yields of all 23 °C curves
  (their points up to the load maximum, where the specimen is still homogeneous): the
  stage-1 values come from true curves, which engineering data give only up to there (the
  crosshead strain is not the gauge strain). The paper took A from test 1 and C from test 3
  alone; with one short curve each, 1 % noise scatters C by 2.9 % rms (7.9 % at worst over
  12 seeds, stand-in FE); the ten 23 °C yields give 1.0 % rms (1.7 % at worst), and every
  value of the sequence lands within 1.7 % of Table 7 (theta_trans within 0.23 K).
- theta_trans and m are fitted on the 40 and 60 °C curves up to engineering strain 0.8
  (THERMAL_STEP_MAX_STRAIN). Further on, the adiabatic neck at 40 °C heats past theta_trans
  and softens away (data/reference: 8.5 MPa at 0.9, 2.8 MPa at 1.2; the 60 °C run stops at
  0.905), and the strain where that collapse starts moves so steeply with the values that the
  FE error jumps: two runs 0.1 % apart in the values differed 9x in that curve's chi-square,
  and on the whole curves the step missed Table 7 by m -5.4 % and theta_trans +3.9 K from
  Table 3. The flow stress level before the collapse carries theta_trans and m (through
  1 - theta_hat^m at two temperatures above theta_trans); on it the step alone lands at
  m -0.3 %, theta_trans +0.1 K (coarse FE on data/reference, from Table 3's m and
  theta_trans). The step-6 comparison still runs the whole curves.

A step whose curves are not in the dataset is skipped and the result says so.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

from calibration.data.conditions import at_condition, crosshead_to_rate
from calibration.data.tensile import TensileCurve
from calibration.fe_fit import FEFitOptions, curve_task, fe_on_data, fit_fe
from calibration.fitting import rms
from material.fileio import InputError
from material.params import Material, jc_values

PEAK_SEARCH_STRAIN = 0.5  # the load maximum of the yield is before this engineering strain
# The theta_trans-m step fits the 40 and 60 °C curves up to this engineering strain, before
# the adiabatic neck's thermal collapse (module docstring).
THERMAL_STEP_MAX_STRAIN = 0.8


@dataclass(frozen=True)
class Step:
    """One step: tune ``free`` on the curves at ``conditions`` ((°C, mm/min) pairs), or with
    no free values, compare the FE model with them."""

    name: str
    conditions: tuple[tuple[float, float], ...]
    free: tuple[str, ...] = ()
    up_to_peak: bool = False  # only the points up to the load maximum
    max_strain: float | None = None  # only the points up to this engineering strain


RATES_23C = (*((23.0, v * 60.0) for v in (0.1, 1.0, 10.0, 100.0, 500.0)),  # mm/s
             *((23.0, v) for v in (10.0, 25.0, 65.0, 180.0, 500.0)))  # mm/min
SEQUENCE = (
    Step("A and C from the yields at 23 °C (up to the load maximum)", RATES_23C,
         ("A_MPa", "C"), True),
    Step("n (with B) from 23 °C, 500 mm/min", ((23, 500),), ("B_MPa", "n")),
    Step("check at 23 °C, 10/25/65/180 mm/min", ((23, 10), (23, 25), (23, 65), (23, 180))),
    Step("theta_trans (with m) from 40 and 60 °C, 10 mm/min "
         f"(up to strain {THERMAL_STEP_MAX_STRAIN:g})",
         ((40, 10), (60, 10)), ("theta_trans_K", "m"), max_strain=THERMAL_STEP_MAX_STRAIN),
    Step("n (with B) recalibrated at 23 °C, 500 mm/min", ((23, 500),), ("B_MPa", "n")),
    Step("compare at 40 and 60 °C, 10 mm/min", ((40, 10), (60, 10))),
)


@dataclass
class StepResult:
    step: Step
    curve_ids: list[str]
    values: dict[str, float]  # all Johnson–Cook values after the step
    std_errors: dict[str, float] = field(default_factory=dict)  # of the step's free values
    rmse_MPa: dict[str, float] = field(default_factory=dict)  # noqa: N815 (FE, per curve)
    iterations: int = 0
    converged: bool = True
    skipped: str = ""
    stop: str = ""  # of the step's FE fit: converged, stalled, max_iterations

    def as_dict(self) -> dict:
        return {"step": self.step.name, "free": list(self.step.free),
                "curves": self.curve_ids, "values": self.values,
                "std_errors": self.std_errors, "rmse_MPa": self.rmse_MPa,
                "fe_iterations": self.iterations, "converged": self.converged,
                "stop": self.stop,
                **({"skipped": self.skipped} if self.skipped else {})}


@dataclass
class Stage2Result:
    material: Material
    values: dict[str, float]
    steps: list[StepResult]
    fe_runs: int


def up_to_load_maximum(curve: TensileCurve) -> TensileCurve:
    """The curve's points up to its largest stress before PEAK_SEARCH_STRAIN."""
    early = np.flatnonzero(curve.strain <= PEAK_SEARCH_STRAIN)
    return curve.points(slice(int(early[np.argmax(curve.stress_MPa[early])]) + 1))


def up_to_strain(curve: TensileCurve, max_strain: float) -> TensileCurve:
    """The curve's points up to engineering strain ``max_strain``."""
    end = int(np.searchsorted(curve.strain, max_strain * (1 + 1e-12), side="right"))
    return curve.points(slice(end))


def curves_at(curves: Sequence[TensileCurve], temperature_C: float, mm_per_min: float
              ) -> list[TensileCurve]:
    return at_condition(curves, temperature_C, crosshead_to_rate(mm_per_min))


def fit_stage2(curves: Sequence[TensileCurve], start: Material, runner,
               options: FEFitOptions | None = None,
               sequence: Sequence[Step] = SEQUENCE,
               progress: Callable[[str], None] | None = None) -> Stage2Result:
    """Run ``sequence`` from ``start`` (the stage-1 set) on engineering ``curves``."""
    say = progress or (lambda _: None)
    options = options or FEFitOptions()
    wrong = [c.curve_id for c in curves if c.measure != "engineering"]
    if wrong:
        raise InputError(f"stage 2: curves {', '.join(wrong)}: expected measure "
                         "'engineering' (the FE dog-bone's output)")
    material, results, fe_runs = start, [], 0
    for step in sequence:
        picked = [c for t, v in step.conditions for c in curves_at(curves, t, v)]
        if step.up_to_peak:
            picked = [up_to_load_maximum(c) for c in picked]
        if step.max_strain is not None:
            picked = [up_to_strain(c, step.max_strain) for c in picked]
        ids = [c.curve_id for c in picked]
        if not picked:
            results.append(StepResult(step, ids, jc_values(material), skipped=(
                "no curve at " + ", ".join(f"{t:g} °C and {v:g} mm/min"
                                           for t, v in step.conditions))))
            say(f"{step.name}: skipped (no curve)")
            continue
        if step.free:
            fit = fit_fe(picked, material, runner,
                         dataclasses.replace(options, free=step.free),
                         progress=lambda line, s=step: say(f"{s.name}: {line}"))
            # one name for every step's FE runs: the name is part of their cache keys
            material = dataclasses.replace(fit.material, name=start.name)
            fe_runs += fit.fe_runs
            results.append(StepResult(step, ids, jc_values(material), fit.std_errors,
                                      fit.rmse_MPa, len(fit.iterations) - 1, fit.converged,
                                      stop=fit.stop))
        else:
            out = runner.map([curve_task(material, c, options.thermal, options.mesh)
                              for c in picked])
            fe_runs += runner.computed
            rmse = {}
            for r, c in zip(out, picked, strict=True):
                fe, reached = fe_on_data(r, c)
                rmse[c.curve_id] = rms([(fe - c.stress_MPa)[reached]])
            results.append(StepResult(step, ids, jc_values(material), rmse_MPa=rmse))
        say(f"{step.name}: " + ", ".join(f"{k}={results[-1].values[k]:.5g}"
                                          for k in step.free) + " FE rmse "
            + ", ".join(f"{k} {v:.3f}" for k, v in results[-1].rmse_MPa.items()) + " MPa")
    material = dataclasses.replace(material, name=f"{start.name}-stage2")
    return Stage2Result(material, jc_values(material), results, fe_runs)
