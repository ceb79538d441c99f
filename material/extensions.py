"""Registry of constitutive extensions to Johnson–Cook, and the kernel code that applies them.

Each extension adds a physically motivated term with its own coefficients and reduces to the
paper's Johnson–Cook model (Eqs. 1–2) when its leading coefficient is zero. The coefficients
live in slots of the packed parameter array after the fixed ones, so the FE and SPH solvers run
any extension without being edited: they call :func:`material.johnson_cook.flow_stress` and
:func:`material.elasticity.moduli`, which call the two hooks below.

Adding an extension = one :func:`_register` call here plus its term in the matching hook.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit

from material import layout


@dataclass(frozen=True)
class Coefficient:
    """One coefficient of an extension; the unit is in the name (TOML key)."""

    name: str
    default: float
    lower: float
    upper: float
    free: bool  # fitted by default when the extension is switched on
    doc: str


@dataclass(frozen=True)
class Extension:
    name: str
    acts_on: str  # "flow_stress" or "modulus"
    covariate: str  # the data-format §4 covariate its residual follows
    equation: str
    meaning: str
    reference: str
    coefficients: tuple[Coefficient, ...]

    @property
    def leading(self) -> Coefficient:
        """The coefficient whose zero switches the extension off."""
        return self.coefficients[0]


REGISTRY: dict[str, Extension] = {}
_SLOTS: dict[tuple[str, str], int] = {}


def _register(ext: Extension) -> None:
    REGISTRY[ext.name] = ext
    for coef in ext.coefficients:
        _SLOTS[(ext.name, coef.name)] = layout.EXTENSIONS_START + len(_SLOTS)


def slot(extension: str, coefficient: str) -> int:
    """Index of a coefficient in the packed parameter array."""
    return _SLOTS[(extension, coefficient)]


_register(Extension(
    name="rate_dependent_modulus",
    acts_on="modulus",
    covariate="strain_rate",
    equation="E(T, rate) = E(T) * (1 + k_E * ln(max(rate, eps0) / eps0))",
    meaning="the elastic modulus rises with strain rate (paper §4); rate is the von Mises "
    "equivalent of the deviatoric strain increment divided by the time step",
    reference="paper §4; Mulliken & Boyce 2006, Int. J. Solids Struct. 43:1331 (rate-dependent "
    "modulus of glassy polymers)",
    coefficients=(
        Coefficient("k_E", 0.0, 0.0, 1.0, True, "modulus rise per e-fold of strain rate"),
    ),
))
_register(Extension(
    name="continuous_transition",
    acts_on="flow_stress",
    covariate="temperature",
    equation="sigma = sigma_JC * (1 - depth * (1 + tanh((T - T_mid_K) / width_K)) / 2)",
    meaning="thermal softening that begins below theta_trans across the order-disorder "
    "transition (23-42 °C), not a power of one linear ramp (paper §3.3)",
    reference="paper §3.3; Kalista & Ward 2007, J. R. Soc. Interface 4:405 (order-disorder "
    "transition of EMAA ionomers)",
    coefficients=(
        Coefficient("depth", 0.0, 0.0, 0.9, True, "fraction of strength lost across it"),
        Coefficient("T_mid_K", 305.5, 290.0, 320.0, True, "middle of the transition, K"),
        Coefficient("width_K", 5.0, 1.0, 15.0, False, "half-width of the transition, K"),
    ),
))
_register(Extension(
    name="nonlinear_rate_sensitivity",
    acts_on="flow_stress",
    covariate="strain_rate",
    equation="rate factor = 1 + C ln(rate / eps0) + C2 * ln(1 + rate / rate2_per_s)",
    meaning="flow stress not linear in ln(rate): a second Eyring process becomes active "
    "above rate2 (Ree-Eyring)",
    reference="Ree & Eyring 1955, J. Appl. Phys. 26:793; Richeton et al. 2006, Polymer "
    "47:5970 (two-process rate sensitivity of polymer yield)",
    coefficients=(
        Coefficient("C2", 0.0, 0.0, 1.0, True, "extra rate sensitivity above rate2"),
        Coefficient("rate2_per_s", 1.0, 1e-3, 1e3, True, "onset rate of the second process"),
    ),
))

_register(Extension(
    name="yield_peak",
    acts_on="flow_stress",
    covariate="plastic_strain",
    equation="A -> A * (1 + peak * exp(-eps_p / eps_soft)): a yield peak that softens to A "
    "over a plastic strain of about eps_soft",
    meaning="intrinsic strain softening after yield (a yield drop), from the breakdown of the "
    "as-moulded structure; the paper saw no significant peak (§3.3), so a fit tests that",
    reference="Boyce, Parks & Argon 1988, Mech. Mater. 7:15 (intrinsic softening of glassy "
    "polymers); Hasan & Boyce 1995, Polym. Eng. Sci. 35:331",
    coefficients=(
        Coefficient("peak", 0.0, 0.0, 1.0, True, "relative height of the yield peak"),
        Coefficient("eps_soft", 0.03, 0.005, 0.2, True, "plastic strain of the softening"),
    ),
))
_register(Extension(
    name="temperature_dependent_hardening",
    acts_on="flow_stress",
    covariate="temperature",
    equation="B -> B * exp(-k_B * (T - T_ref_K)): strain hardening that weakens with "
    "temperature, apart from the thermal factor on the whole flow stress",
    meaning="the strain-hardening modulus of a polymer falls with temperature faster than its "
    "yield stress (entanglement network relaxing), so one thermal factor on A + B eps^n "
    "cannot fit both",
    reference="van Melick, Govaert & Meijer 2003, Polymer 44:2493 (origin of strain "
    "hardening in glassy polymers); Haward 1993, Macromolecules 26:5860",
    coefficients=(
        Coefficient("k_B", 0.0, -0.05, 0.1, True, "relative fall of B per kelvin [1/K]"),
        Coefficient("T_ref_K", 296.15, 200.0, 400.0, False, "temperature where B is B, K"),
    ),
))

N_SLOTS = len(_SLOTS)
# the slots of the extensions on the modulus (modulus_factor reads them)
MODULUS_EXTENSION_SLOTS = tuple(index for (name, _), index in _SLOTS.items()
                                if REGISTRY[name].acts_on == "modulus")
PACKED_SIZE = layout.EXTENSIONS_START + N_SLOTS

# Slot constants, frozen into the compiled kernels below.
_K_E = slot("rate_dependent_modulus", "k_E")
_DEPTH = slot("continuous_transition", "depth")
_T_MID = slot("continuous_transition", "T_mid_K")
_WIDTH = slot("continuous_transition", "width_K")
_C2 = slot("nonlinear_rate_sensitivity", "C2")
_RATE2 = slot("nonlinear_rate_sensitivity", "rate2_per_s")
_PEAK = slot("yield_peak", "peak")
_EPS_SOFT = slot("yield_peak", "eps_soft")
_K_B = slot("temperature_dependent_hardening", "k_B")
_T_REF = slot("temperature_dependent_hardening", "T_ref_K")


def defaults() -> np.ndarray:
    """Extension slots with every extension switched off (its other defaults kept)."""
    values = np.zeros(N_SLOTS)
    for (name, coef), index in _SLOTS.items():
        values[index - layout.EXTENSIONS_START] = next(
            c.default for c in REGISTRY[name].coefficients if c.name == coef
        )
    return values


@njit(cache=True)
def modulus_factor(p, rate):
    """Factor on E(T) and its derivative with respect to the total strain rate."""
    eps0 = p[layout.EPS0]
    k_E = p[_K_E]
    if k_E == 0.0 or rate <= eps0:
        return 1.0, 0.0
    return 1.0 + k_E * np.log(rate / eps0), k_E / rate


@njit(cache=True)
def flow_stress_with_extensions(p, eps_p, T, rate, h, dh, R, dR, theta_factor):
    """Compose hardening h = A + B eps_p^n, rate factor R and thermal factor with every
    extension term.

    Returns the flow stress and its derivatives with respect to plastic strain and plastic
    strain rate.
    """
    k_B = p[_K_B]
    if k_B != 0.0:  # scales the B eps_p^n part only
        A = p[layout.A]
        f = np.exp(-k_B * (T - p[_T_REF]))
        h = A + (h - A) * f
        dh *= f
    peak = p[_PEAK]
    if peak != 0.0:  # adds A * peak * exp(-eps_p / eps_soft)
        A = p[layout.A]
        decay = peak * np.exp(-max(eps_p, 0.0) / p[_EPS_SOFT])
        h += A * decay
        dh -= A * decay / p[_EPS_SOFT]
    C2 = p[_C2]
    if C2 != 0.0:
        rate2 = p[_RATE2]
        R += C2 * np.log1p(rate / rate2)
        dR += C2 / (rate2 + rate)
    depth = p[_DEPTH]
    if depth != 0.0:
        theta_factor *= 1.0 - depth * 0.5 * (1.0 + np.tanh((T - p[_T_MID]) / p[_WIDTH]))
    return h * R * theta_factor, dh * R * theta_factor, h * dR * theta_factor
