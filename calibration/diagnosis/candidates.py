"""The candidates a diagnosis tries: every constitutive extension of material/extensions.py,
and one effect of the test rather than of the material.

``self_heating``: a curve logged as isothermal whose specimen heated by its own plastic work
(the paper measured a 32 °C gauge at 500 mm/s, §3.2). It is not a constitutive term, so it is
not in material/: the FE and SPH solvers already heat by beta tau d eps_p. In the diagnosis it
switches the material-point model to adiabatic heating (docs/data-formats.md §2) with the
fraction of
the plastic work that stays in the specimen fitted:

    beta_test(rate) = beta / (1 + rate_th / rate)

A test is isothermal when it lasts much longer than heat takes to leave the specimen and
adiabatic when it is much shorter; for a 2 mm specimen (half-thickness h = 1 mm, diffusivity
k / (rho cp) = 1.1e-7 m2/s) heat leaves in h^2 / alpha = 9 s, and a test to strain 1 at rate
r lasts 1 / r, so the crossover rate_th is near 0.1 1/s. beta = 0 is isothermal, exactly.
Curves with a measured temperature column are driven by that column whatever the candidate.
"""

from __future__ import annotations

from material import extensions
from material.extensions import Coefficient, Extension

SELF_HEATING = Extension(
    name="self_heating",
    acts_on="thermal",
    covariate="strain_rate",
    equation="rho cp dT = beta / (1 + rate_th / rate) * tau * d eps_p in tests logged "
    "isothermal (beta = 0: isothermal)",
    meaning="the specimen heated by its own plastic work in tests logged as isothermal, which "
    "softens the fast tests more the further they are drawn (thermomechanical coupling)",
    reference="Arruda, Boyce & Jayachandran 1995, Mech. Mater. 19:193 (thermomechanical "
    "coupling in the large-strain deformation of glassy polymers); paper §3.2 (32 °C gauge at "
    "500 mm/s)",
    coefficients=(
        Coefficient("beta", 0.0, 0.0, 1.0, True,
                    "fraction of the plastic work that heats a fast (adiabatic) test"),
        Coefficient("rate_th_per_s", 0.1, 1e-4, 1e2, True,
                    "rate of the isothermal-adiabatic crossover, 1/s"),
    ),
)

CANDIDATES: dict[str, Extension] = {**extensions.REGISTRY, SELF_HEATING.name: SELF_HEATING}


def coefficient(name: str, coef: str) -> Coefficient:
    return next(c for c in CANDIDATES[name].coefficients if c.name == coef)
