"""Plain-words explanations of diagnosis findings, with the numbers an engineer can check."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from calibration.diagnosis.candidates import CANDIDATES, coefficient
from material.units import KELVIN

if TYPE_CHECKING:
    from calibration.diagnosis.model import Diagnosis, Finding



def worst_curves(d: Diagnosis, f: Finding, count: int = 2) -> list[int]:
    """The curves whose held-out error the finding's extension lowers most."""
    base = d.baseline.heldout_MPa
    ext = f.evaluated.heldout_MPa if f.evaluated else d.extended.heldout_MPa
    drop = [float(np.mean(b**2) - np.mean(e**2)) for b, e in zip(base, ext, strict=True)]
    if f.evaluated is None:  # unexplained: where the final model errs most
        drop = [float(np.mean(e**2)) for e in ext]
    return sorted(range(len(drop)), key=lambda i: -drop[i])[:count]


def where(d: Diagnosis, f: Finding) -> str:
    """Which curves the baseline misses most, that the finding's extension fixes."""
    picks = worst_curves(d, f)
    rms = [float(np.sqrt(np.mean(d.baseline.heldout_MPa[i] ** 2))) for i in picks]
    return ("The baseline Johnson–Cook fit misses most on " + " and ".join(
        f"{d.curves[i].curve_id} ({r:.2f} MPa rms held out)" for i, r in
        zip(picks, rms, strict=True)) + ".")


def _coefficient(mat, ext: str, name: str) -> float:
    """An extension coefficient of ``mat``: its own value or the registry default."""
    default = coefficient(ext, name).default
    return mat.extensions.get(ext, {}).get(name, default)


def model_of(d: Diagnosis, f: Finding):
    """The fit whose values a finding reports: the final extended model when the finding is
    in it (its values are fitted with the other findings' terms present), else its own."""
    if f.effect in d.extended.fit.spec.extensions:
        return d.extended.fit
    return f.evaluated.fit


def effect_numbers(d: Diagnosis, f: Finding) -> str:
    """The fitted values of a finding's extension, in words."""
    fit = model_of(d, f)
    v, mat = fit.values, fit.material
    rates = [c.strain_rate_per_s for c in d.curves]
    temps = [c.temperature_C for c in d.curves]
    eps0 = mat.johnson_cook.eps0_per_s
    fast = max(rates)
    if f.effect == "rate_dependent_modulus":
        k = v["rate_dependent_modulus.k_E"]
        rise = k * math.log(max(fast, eps0) / eps0)
        return (f"Fitted k_E = {k:.4g}: the elastic modulus at the fastest test "
                f"({fast:.3g} 1/s) is {100 * rise:.1f} % above its quasi-static E(T).")
    if f.effect == "continuous_transition":
        depth, mid = v["continuous_transition.depth"], v["continuous_transition.T_mid_K"]
        width = _coefficient(mat, "continuous_transition", "width_K")
        return (f"Fitted depth = {depth:.3g}, T_mid = {mid - KELVIN:.1f} °C: the flow stress "
                f"loses {100 * depth:.0f} % across {mid - 2 * width - KELVIN:.0f}–"
                f"{mid + 2 * width - KELVIN:.0f} °C, beginning below theta_trans = "
                f"{mat.johnson_cook.theta_trans_K - KELVIN:.1f} °C where Johnson–Cook has no "
                "softening at all.")
    if f.effect == "nonlinear_rate_sensitivity":
        c2, r2 = v["nonlinear_rate_sensitivity.C2"], v["nonlinear_rate_sensitivity.rate2_per_s"]
        return (f"Fitted C2 = {c2:.3g} with onset rate {r2:.3g} 1/s: at the fastest test "
                f"({fast:.3g} 1/s) the flow stress is {100 * c2 * math.log1p(fast / r2):.1f} % "
                "above the straight line in ln(rate) that Johnson–Cook allows.")
    if f.effect == "yield_peak":
        peak, soft = v["yield_peak.peak"], v["yield_peak.eps_soft"]
        return (f"Fitted peak = {peak:.3g}, eps_soft = {soft:.3g}: the yield stress overshoots "
                f"A by {100 * peak:.1f} % and softens to it within a plastic strain of about "
                f"{3 * soft:.2g}.")
    if f.effect == "temperature_dependent_hardening":
        k = v["temperature_dependent_hardening.k_B"]
        ref = _coefficient(mat, "temperature_dependent_hardening", "T_ref_K") - KELVIN
        lo, hi = min(temps), max(temps)
        return (f"Fitted k_B = {k:.4g} 1/K: the hardening coefficient B is "
                f"{math.exp(-k * (lo - ref)):.2f}x its {ref:g} °C value at {lo:g} °C and "
                f"{math.exp(-k * (hi - ref)):.2f}x at {hi:g} °C.")
    if f.effect == "self_heating":
        beta, rate_th = v["self_heating.beta"], v["self_heating.rate_th_per_s"]
        slow = min(rates)
        return (f"Fitted beta = {beta:.3g}, rate_th = {rate_th:.3g} 1/s: the fastest test "
                f"({fast:.3g} 1/s) kept {beta / (1 + rate_th / fast):.2f} of its plastic work as "
                f"heat and the slowest ({slow:.3g} 1/s) {beta / (1 + rate_th / slow):.2f} (the "
                "paper's inelastic heat fraction is 0.9).")
    raise KeyError(f.effect)


def explain(d: Diagnosis, f: Finding) -> str:
    """One or two sentences: where the baseline errs, the cause, the fitted values."""
    if f.evaluated is None:
        s = f.structure
        return (f"{where(d, f)} After the selected extensions the residuals still follow "
                f"{s.covariate.replace('_', ' ')} (chi2 = {s.chi2:.1f} on {s.dof} cells, "
                f"p = {s.p_value:.1e}), and none of the candidates "
                f"({', '.join(d.candidates)}) explains it.")
    return f"{where(d, f)} Cause: {cause(f)}. {effect_numbers(d, f)}"


def cause(f: Finding) -> str:
    meaning = CANDIDATES[f.effect].meaning
    return meaning[0].upper() + meaning[1:]
