"""The baseline of a diagnosis on engineering curves: Johnson–Cook with the FE dog-bone.

Engineering curves (crosshead strain, force over the initial section) include necking and
the specimen's geometry, which the material point does not. The diagnosis fits many models
(Johnson–Cook, each candidate, each cross-validation fold), far too many for FE runs inside
every least squares. It reuses the defect correction of ``fe_fit``:

1. Johnson–Cook is fitted to all curves with the FE model in the loop (``fe_fit.fit_fe``);
   at its fixed point the homogeneous bar plus the FE defect d_i equals the FE curve.
2. Every model of the diagnosis is then the bar plus that defect, held fixed:
   ``DefectPath.run`` = H_i(p) + d_i. A candidate changes the material, not the specimen,
   so the defect (necking, fillets, crosshead compliance) changes only to second order in
   the candidate's coefficient; the FE check (:func:`fe_check`) measures what that costs by
   running the FE model at the selected model's values.
3. Points the FE run did not reach (it stopped before the data's end) have no defect and are
   left out; ``dropped_points`` says how many.

The test effect ``self_heating`` is not a candidate here: the FE runs already heat the
specimen (adiabatic with the base set's beta), so the baseline is not isothermal.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from calibration.data.tensile import TensileCurve
from calibration.fe_fit import (
    BarPath,
    FEFit,
    FEFitOptions,
    curve_task,
    fe_on_data,
    fit_fe,
)
from calibration.fitting import rms
from material.params import Material


@dataclass(frozen=True)
class DefectPath:
    """A curve's homogeneous bar corrected by the FE defect [MPa] at its points."""

    bar: BarPath
    defect_MPa: np.ndarray  # noqa: N815
    thermal: str

    def run(self, material: Material, heating: tuple[float, float] | None = None
            ) -> tuple[np.ndarray, np.ndarray]:
        """Engineering stress [MPa] and the bar's plastic strain at the curve's points."""
        if heating is not None:
            raise ValueError("DefectPath: the FE baseline heats by itself; no self_heating")
        stress, eps_p = self.bar.run(material, self.thermal)
        return stress + self.defect_MPa, eps_p


@dataclass
class FEBaseline:
    """What the diagnosis needs of the FE model: a forward runner and the fit's options."""

    runner: object  # calibration.forward.ForwardRunner or anything with map() and computed
    options: FEFitOptions = FEFitOptions(mesh="default")


@dataclass
class EngineeringBaseline:
    fit: FEFit
    curves: tuple[TensileCurve, ...]  # the points the final FE runs reached
    paths: list[DefectPath]
    dropped_points: dict[str, int]


def engineering_baseline(curves: Sequence[TensileCurve], base: Material, fe: FEBaseline,
                         progress: Callable[[str], None] | None = None
                         ) -> EngineeringBaseline:
    """Johnson–Cook fitted with the FE model in the loop, and the defect paths at its
    values (module docstring)."""
    fit = fit_fe(curves, base, fe.runner, fe.options, progress=progress)  # type: ignore[arg-type]
    kept, paths, dropped = [], [], {}
    for c, fe_stress, reached in zip(curves, fit.fe_curves, fit.fe_reached, strict=True):
        short = c.points(reached)
        bar = BarPath.of(short)
        defect = fe_stress[reached] - bar.stress_eng_MPa(fit.material, fe.options.thermal)
        kept.append(short)
        paths.append(DefectPath(bar, defect, fe.options.thermal))
        if (~reached).any():
            dropped[c.curve_id] = int((~reached).sum())
    return EngineeringBaseline(fit, tuple(kept), paths, dropped)


def fe_check(curves: Sequence[TensileCurve], material: Material, fe: FEBaseline) -> float:
    """RMSE [MPa] of the FE model itself at ``material`` against the curves (the points it
    reaches): the in-sample check that holding the defect fixed did not mislead."""
    results = fe.runner.map([curve_task(material, c, fe.options.thermal, fe.options.mesh)
                             for c in curves])
    errors = []
    for r, c in zip(results, curves, strict=True):
        fe_MPa, reached = fe_on_data(r, c)
        errors.append((fe_MPa - c.stress_MPa)[reached])
    return rms(errors)
