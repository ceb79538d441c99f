"""Diagnosis: what Johnson–Cook gets wrong in a tensile dataset, which extension explains it,
and how much that gains on curves the fit did not see.

Procedure (documented for the user in docs/diagnose.md):

1. Baseline: Johnson–Cook (A, B, n, C, m, theta_trans) fitted jointly to all curves with the
   material-point model (``point_fit``), weighted by each point's noise.
2. Held-out error: the conditions (temperature, rate) are dealt round-robin into ``folds``
   groups; each group's curves are predicted by a fit to the others (warm-started from the
   fit to all). Held-out RMSE [MPa] pools every point once. ``folds = 0`` leaves one
   condition out at a time.
3. Forward selection: each candidate of ``calibration.diagnosis.candidates`` not yet in the model
   is added and refitted. A candidate qualifies when its drop in chi-square is significant
   (likelihood ratio, chi-square with as many degrees of freedom as it adds coefficients, at
   ALPHA shared among the candidates: Bonferroni), when it lowers the Bayesian information
   criterion (drop > k ln N), and when it lowers the held-out RMSE (checked for the three
   significant candidates with the largest drops) by at least MIN_HELDOUT_GAIN. The
   qualifying candidate with the lowest held-out RMSE joins; the round repeats until none
   qualifies. So the fewest terms that explain the data are kept, two effects are found
   when two are present, and pure noise gives no finding.
4. What remains: the residual structure tests (``residuals.structure``) on the final model;
   a covariate still significant at ALPHA (Bonferroni over the covariates) becomes an
   ``unexplained`` finding with that covariate.

Each finding's ``gain`` is, as docs/data-formats.md §4 defines it, the held-out RMSE of the baseline
over that of Johnson–Cook with that finding's extension alone; ``marginal_gain`` is the gain
of adding it to the findings selected before it.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import numpy as np
from scipy.stats import chi2 as chi2_dist

from calibration.data.conditions import CONDITION_TOLERANCE_C, rate_matches
from calibration.data.tensile import TensileDataset
from calibration.diagnosis.candidates import CANDIDATES, SELF_HEATING
from calibration.diagnosis.fe_baseline import FEBaseline, engineering_baseline, fe_check
from calibration.diagnosis.model import ALPHA, Diagnosis, Evaluated, Finding
from calibration.diagnosis.point_fit import ModelSpec, PointModel
from calibration.diagnosis.residuals import COVARIATES, structure
from calibration.fitting import rms
from material.fileio import InputError
from material.params import Material

DEFAULT_FOLDS = 5
# A fold starts at the fit to all curves, a few steps from its own optimum, and its values
# only need to predict the held-out curves to well below the noise: 1e-5 on the cost.
FOLD_MAX_NFEV = 20
HELDOUT_TOP = 3
# A candidate must cut the held-out RMSE by 1 %: early-stopped fold fits wobble by about that
# much (docs/diagnose.md; a 1e-12 change of the return map's path once moved one candidate's
# held-out RMSE from 0.733 to 0.609 MPa against the baseline's 0.610, a gain of 1.0007).
MIN_HELDOUT_GAIN = 1.01
# Fits to all curves: 1e-6 relative on the chi-square is 0.003 of a 3000-point dataset, far
# below the likelihood-ratio threshold (about 14), and a third of the cost of 1e-10.
FIT_TOL = 1e-6
FOLD_TOL = 1e-5


def condition_folds(curves: Sequence, folds: int) -> list[list[int]]:
    """Curve indices per fold: conditions (temperature within 1 °C, rate within 5 %) sorted
    by (temperature, rate) and dealt round-robin, so that each fold spans the range."""
    conditions: list[tuple[float, float]] = []
    label = []
    for c in curves:
        for j, (t, r) in enumerate(conditions):
            if (abs(c.temperature_C - t) <= CONDITION_TOLERANCE_C
                    and rate_matches(c.strain_rate_per_s, r)):
                label.append(j)
                break
        else:
            conditions.append((c.temperature_C, c.strain_rate_per_s))
            label.append(len(conditions) - 1)
    if len(conditions) < 2:
        raise InputError("diagnose: expected curves at two or more test conditions, to hold "
                         "one out, got one")
    order = sorted(range(len(conditions)), key=lambda j: conditions[j])
    k = len(conditions) if folds == 0 else min(folds, len(conditions))
    group = {j: rank % k for rank, j in enumerate(order)}
    return [[i for i, j in enumerate(label) if group[j] == f] for f in range(k)]


class Diagnoser:
    """Fits, held-out predictions and the selection of one diagnosis."""

    def __init__(self, dataset: TensileDataset, base: Material, folds: int = DEFAULT_FOLDS,
                 progress: Callable[[str], None] | None = None, threads: int | None = None,
                 fe: FEBaseline | None = None):
        """fe: the FE model for engineering curves (required for them, unused for true
        curves)."""
        self.dataset, self.base = dataset, base
        self.progress = progress or (lambda _: None)
        self.fe, self.engineering = fe, None
        measures = sorted({c.measure for c in dataset.curves})
        if measures == ["true"]:
            self.curves = dataset.curves
            self.model = PointModel(self.curves, threads)
            self.candidates = sorted(CANDIDATES)
        elif measures == ["engineering"]:
            if fe is None:
                raise InputError("diagnose: engineering curves need the FE baseline; no FE "
                                 "runner was given", file=str(dataset.root))
            self.engineering = engineering_baseline(dataset.curves, base, fe, self.progress)
            self.curves = self.engineering.curves
            self.base = self.engineering.fit.material  # E, eps0, ... and the start values
            self.model = PointModel(self.curves, threads, self.engineering.paths)
            self.candidates = sorted(n for n in CANDIDATES if n != SELF_HEATING.name)
        else:
            raise InputError(f"diagnose: the curves mix measures {' and '.join(measures)}: "
                             "expected one measure in a dataset (true: material-point "
                             "baseline; engineering: FE baseline)", file=str(dataset.root))
        self.folds = condition_folds(self.curves, folds)
        self.log: list[dict] = []
        self.n_points = sum(c.strain.size for c in self.curves)

    def evaluate(self, spec: ModelSpec, x0: np.ndarray | None = None) -> Evaluated:
        fit = self.model.fit(spec, self.base, x0=x0, tol=FIT_TOL)
        out = self.model.run(fit.material, range(len(self.curves)),
                             fit.heating)
        model = [s for s, _ in out]
        eps_p = [e for _, e in out]
        res = [m - c.stress_MPa for m, c in zip(model, self.curves, strict=True)]
        z = [self.model.standardized(i, r) for i, r in enumerate(res)]
        ev = Evaluated(fit, rms(res), [rms([r]) for r in res], model_MPa=model,
                       eps_p=eps_p, structure=structure(self.curves, z, eps_p))
        self.log.append({"event": "fit", "model": spec.name, "chi2": round(fit.chi2, 3),
                         "rmse_MPa": round(ev.rmse_MPa, 5), "nfev": fit.nfev,
                         "values": fit.values})
        self.progress(f"fit {spec.name}: rmse {ev.rmse_MPa:.4f} MPa, chi2/N "
                      f"{fit.chi2 / fit.n_points:.3f}")
        return ev

    def heldout(self, ev: Evaluated) -> Evaluated:
        """Held-out predictions of every curve (once), and their pooled RMSE."""
        if ev.heldout_rmse_MPa is not None:
            return ev
        n = len(self.curves)
        predicted: list[np.ndarray | None] = [None] * n
        for fold in self.folds:
            train = [i for i in range(n) if i not in fold]
            fit = self.model.fit(ev.fit.spec, self.base, train, x0=ev.fit.x,
                                 max_nfev=FOLD_MAX_NFEV, tol=FOLD_TOL)
            for i, (s, _) in zip(fold, self.model.run(fit.material, fold, fit.heating),
                                 strict=True):
                predicted[i] = s - self.curves[i].stress_MPa
        ev.heldout_MPa = predicted  # type: ignore[assignment]
        ev.heldout_rmse_MPa = rms(predicted)  # type: ignore[arg-type]
        self.log.append({"event": "heldout", "model": ev.fit.spec.name,
                         "heldout_rmse_MPa": round(ev.heldout_rmse_MPa, 5)})
        self.progress(f"held out {ev.fit.spec.name}: rmse {ev.heldout_rmse_MPa:.4f} MPa")
        return ev

    def extend(self, current: Evaluated, name: str) -> Evaluated:
        """``current`` plus extension ``name``, warm-started from current's values."""
        spec = current.fit.spec.with_extension(name)
        known = current.fit.values
        start = spec.start(self.base)
        x0 = np.array([known.get(k, s) for k, s in zip(spec.keys(), start, strict=True)])
        return self.evaluate(spec, x0)

    def likelihood_ratio(self, smaller: Evaluated, larger: Evaluated) -> tuple[float, bool]:
        """p-value of the chi-square drop, and whether it lowers the BIC."""
        k = len(larger.fit.x) - len(smaller.fit.x)
        drop = smaller.fit.chi2 - larger.fit.chi2
        p = float(chi2_dist.sf(max(drop, 0.0), k))
        return p, drop > k * math.log(self.n_points)

    def run(self) -> Diagnosis:
        names = self.candidates
        baseline = self.heldout(self.evaluate(ModelSpec()))
        current, chosen = baseline, []
        single: dict[str, Evaluated] = {}
        p_values: dict[str, float] = {}
        marginal: dict[str, float] = {}
        while len(chosen) < len(names):
            trials = {n: self.extend(current, n) for n in names if n not in chosen}
            if not chosen:
                single.update(trials)
            significant = []
            for name, ev in trials.items():
                p, bic = self.likelihood_ratio(current, ev)
                self.log.append({"event": "test", "model": ev.fit.spec.name, "against":
                                 current.fit.spec.name, "p_value": p, "bic_lower": bic})
                if p < ALPHA / len(names) and bic:
                    significant.append(name)
                    p_values[name] = p
            # Held out: the HELDOUT_TOP significant candidates with the largest chi-square
            # drops (a badly misspecified baseline makes every extra term significant; the
            # ones that explain least are not worth five fold fits each).
            significant.sort(key=lambda n: trials[n].fit.chi2)
            qualified = [n for n in significant[:HELDOUT_TOP]
                         if self.heldout(trials[n]).heldout_rmse_MPa * MIN_HELDOUT_GAIN
                         < current.heldout_rmse_MPa]
            if not qualified:
                break
            best = min(qualified, key=lambda n: trials[n].heldout_rmse_MPa)
            chosen.append(best)
            marginal[best] = current.heldout_rmse_MPa / trials[best].heldout_rmse_MPa
            self.log.append({"event": "select", "effect": best,
                             "marginal_gain": marginal[best]})
            self.progress(f"selected {best} (marginal gain {marginal[best]:.2f})")
            current = trials[best]
        findings = []
        for name in chosen:
            alone = self.heldout(single[name])
            findings.append(Finding(
                name, CANDIDATES[name].covariate, alone,
                baseline.heldout_rmse_MPa / alone.heldout_rmse_MPa, marginal[name],
                p_values[name]))
        findings.extend(self.unexplained(current, baseline))
        findings.sort(key=lambda f: -f.gain)
        return Diagnosis(str(self.dataset.root), self.curves, baseline, current,
                         findings, self.folds, self.log, names,
                         "true" if self.engineering is None else "engineering",
                         self.fe_summary(current), self.model.noise, self.model.sigma)

    def fe_summary(self, final: Evaluated) -> dict | None:
        """The FE fit of the baseline, and the FE model's own RMSE at the final model's
        values when that has extensions (in sample: one FE run per curve)."""
        if self.engineering is None:
            return None
        fit = self.engineering.fit
        out = {"mesh": self.fe.options.mesh, "thermal": self.fe.options.thermal,
               "converged": fit.converged, "iterations": len(fit.iterations) - 1,
               "fe_runs": fit.fe_runs, "fe_runs_total": len(fit.iterations) * len(
                   self.dataset.curves), "values": fit.values, "std_errors": fit.std_errors,
               "stop": fit.stop, "best_iteration": fit.best_iteration,
               "fe_rmse_MPa": fit.iterations[fit.best_iteration]["fe_rmse_MPa"],
               "dropped_points": self.engineering.dropped_points}
        if final.fit.spec.extensions:
            self.progress(f"FE check of {final.fit.spec.name}")
            out["fe_check"] = {"model": final.fit.spec.name, "fe_rmse_MPa": fe_check(
                self.dataset.curves, final.fit.material, self.fe)}
            self.log.append({"event": "fe_check", **out["fe_check"]})
        return out

    def unexplained(self, final: Evaluated, baseline: Evaluated) -> list[Finding]:
        """A covariate along which the final model still leaves significant structure."""
        # Significance by p-value; which covariate by the excess over noise in standard
        # deviations of its chi-square, (chi2 - dof) / sqrt(2 dof): p-values of strong
        # structure all underflow to 0 and cannot rank.
        significant = [s for s in final.structure.values()
                       if s.p_value < ALPHA / len(COVARIATES)]
        if not significant:
            return []
        worst = max(significant, key=lambda s: (s.chi2 - s.dof) / math.sqrt(2 * s.dof))
        self.log.append({"event": "unexplained", **worst.as_dict()})
        return [Finding("unexplained", worst.covariate, None, 1.0, 1.0, worst.p_value,
                        worst)]


def diagnose(dataset: TensileDataset, base: Material, folds: int = DEFAULT_FOLDS,
             progress: Callable[[str], None] | None = None,
             fe: FEBaseline | None = None) -> Diagnosis:
    """Run the whole diagnosis (module docstring); fe: the FE model, for engineering
    curves."""
    return Diagnoser(dataset, base, folds, progress, fe=fe).run()
