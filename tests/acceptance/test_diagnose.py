"""Diagnosis: residual statistics, the joint fit, folds, and hidden effects found blind.

The hidden-effect tests make SYNTHETIC material-point data with `calibration.synth` (the API
of `ionoheal synth`), with the effect's magnitude and the noise seed drawn at random within
the physical ranges below, run the diagnosis without telling it the effect, and check the
name of the first finding and its gain. The draws are reproducible: they come from
IONOHEAL_DIAGNOSE_SEED (default 2026) and the case's name; set it to explore other draws.
"""

from __future__ import annotations

import dataclasses
import json
import os
import zlib
from pathlib import Path

import numpy as np
import pytest

from calibration.data.conditions import CONDITION_SETS
from calibration.data.tensile import TensileDataset
from calibration.diagnosis.select import diagnose
from calibration.synth import synthesize
from tests.cli_runner import run_cli

MASTER_SEED = int(os.environ.get("IONOHEAL_DIAGNOSE_SEED", "2026"))


def _dataset(material, seed: int, noise: float = 0.01) -> TensileDataset:
    curves = synthesize(material, CONDITION_SETS["diagnose"], noise=noise, seed=seed)
    return TensileDataset(Path("synthetic"), tuple(curves),
                          "SYNTHETIC (tests/test_diagnose.py)")


# ------------------------------------------------------------------ hidden effects, blind

def _draw(case: str) -> np.random.Generator:
    return np.random.default_rng([MASTER_SEED, zlib.crc32(case.encode())])


# Physical ranges of each effect, at magnitudes a test would notice (gain >= 1.5):
HIDDEN = {
    # modulus rise of 13-40 % from 10 mm/min to 500 mm/s (polymers: 5-15 % per decade)
    "rate_dependent_modulus": lambda r: {"k_E": r.uniform(0.02, 0.05)},
    # 15-35 % of the strength lost across a transition centred at 27-37 °C (paper §3.3)
    "continuous_transition": lambda r: {"depth": r.uniform(0.15, 0.35),
                                        "T_mid_K": r.uniform(300.0, 310.0)},
    # a second Eyring process adding 8-20 % per e-fold of rate above 0.3-3 1/s
    "nonlinear_rate_sensitivity": lambda r: {"C2": r.uniform(0.08, 0.2),
                                             "rate2_per_s": 10 ** r.uniform(-0.5, 0.5)},
    # a yield drop of 20-30 % over a plastic strain of 0.02-0.04 (glassy polymers)
    "yield_peak": lambda r: {"peak": r.uniform(0.2, 0.3), "eps_soft": r.uniform(0.02, 0.04)},
    # hardening modulus falling 0.5-2 % per kelvin
    "temperature_dependent_hardening": lambda r: {"k_B": r.uniform(0.005, 0.02)},
}


@pytest.mark.parametrize("effect", sorted(HIDDEN))
def test_a_hidden_effect_is_named_first_with_gain(table7, effect) -> None:
    rng = _draw(effect)
    coefs = HIDDEN[effect](rng)
    data = _dataset(table7.with_extension(effect, **coefs), int(rng.integers(2**31)))
    d = diagnose(data, table7)
    assert d.findings, f"{effect} {coefs}: no finding"
    first = d.findings[0]
    assert first.effect == effect, (coefs, [(f.effect, f.gain) for f in d.findings])
    assert first.gain >= 1.5, (coefs, first.gain)


def test_self_heating_of_tests_logged_isothermal_is_named_first(table7) -> None:
    rng = _draw("self_heating")
    beta = float(rng.uniform(0.5, 0.9))  # the paper's inelastic heat fraction is 0.9
    heated = dataclasses.replace(table7, thermal=dataclasses.replace(table7.thermal,
                                                                     beta=beta))
    curves = synthesize(heated, CONDITION_SETS["diagnose"], thermal="adiabatic", noise=0.01,
                        seed=int(rng.integers(2**31)))
    d = diagnose(TensileDataset(Path("synthetic"), tuple(curves), "SYNTHETIC"), table7)
    assert d.findings and d.findings[0].effect == "self_heating", (
        beta, [(f.effect, f.gain) for f in d.findings])
    assert d.findings[0].gain >= 1.5
    # every test was adiabatic: the fitted fraction at the fastest rate is the one hidden
    fitted, rate_th = d.extended.fit.heating
    assert fitted / (1 + rate_th / 22.7) == pytest.approx(beta, abs=0.03)


def test_an_effect_no_candidate_has_is_reported_unexplained(table7) -> None:
    """The data's modulus at 40 °C is 1.3-1.6x Table 2's: no candidate changes E with
    temperature alone, so what remains is named with its covariate."""
    rng = _draw("unexplained")
    el = table7.elasticity
    factor = float(rng.uniform(1.3, 1.6))
    stiff = dataclasses.replace(table7, elasticity=dataclasses.replace(
        el, E_Pa=(el.E_Pa[0], el.E_Pa[1] * factor, el.E_Pa[2])))
    d = diagnose(_dataset(stiff, int(rng.integers(2**31))), table7)
    unexplained = [f for f in d.findings if f.effect == "unexplained"]
    assert unexplained, (factor, [(f.effect, f.gain) for f in d.findings])
    assert unexplained[0].covariate in ("elastic_strain", "temperature")
    # no candidate models it, so none joins (a gain within the fold fits' wobble, 1.0007 for
    # self_heating on one draw, stays out): the model stays Johnson–Cook
    assert [f.effect for f in d.findings] == ["unexplained"]
    assert d.extended.fit.spec.extensions == ()


def test_two_hidden_effects_are_both_found(table7) -> None:
    rng = _draw("pair")
    rdm = HIDDEN["rate_dependent_modulus"](rng)
    ct = HIDDEN["continuous_transition"](rng)
    mat = (table7.with_extension("rate_dependent_modulus", **rdm)
           .with_extension("continuous_transition", **ct))
    d = diagnose(_dataset(mat, int(rng.integers(2**31))), table7)
    names = [f.effect for f in d.findings]
    assert set(names[:2]) == {"rate_dependent_modulus", "continuous_transition"}, (rdm, ct,
                                                                                    names)
    # Each effect alone explains only its part of the baseline's error, so the gain >= 1.5
    # is asserted of the model with both (each finding's own gain was 1.40 and 1.2-1.3 on
    # the default draw); each must still gain on its own.
    gain = d.baseline.heldout_rmse_MPa / d.extended.heldout_rmse_MPa
    assert gain >= 1.5, (rdm, ct, gain)
    assert all(f.gain > 1.05 for f in d.findings[:2]), [(f.effect, f.gain) for f in d.findings]
    assert d.extended.fit.spec.extensions == ("continuous_transition",
                                              "rate_dependent_modulus")


def test_pure_johnson_cook_with_noise_gives_no_finding_end_to_end(tmp_path) -> None:
    """`ionoheal synth` then `ionoheal diagnose`, as a user would run them."""
    seed = int(_draw("null").integers(2**31))
    data, out = tmp_path / "data", tmp_path / "out"
    run_cli("synth", "--params", "table7", "--conditions", "diagnose", "--noise", "0.01",
            "--seed", str(seed), "--out", str(data))
    run_cli("diagnose", str(data), "--out", str(out), "--quiet")
    result = json.loads((out / "diagnosis.json").read_text())
    assert result["findings"] == [], [f["effect"] for f in result["findings"]]
    assert result["extended"]["model"] == "johnson_cook"
    base = result["baseline"]
    assert {"model", "params", "rmse_MPa", "heldout_rmse_MPa", "per_curve"} <= set(base)
    assert len(base["per_curve"]) == len(CONDITION_SETS["diagnose"])
    # the baseline misses by the noise alone: 1 % of stresses of 5-70 MPa
    assert base["heldout_rmse_MPa"] < 1.1 * base["rmse_MPa"]
    assert "No finding" in (out / "report.md").read_text()
    assert (out / "residual_structure.png").stat().st_size > 10_000
    assert len((out / "log.jsonl").read_text().splitlines()) >= 6  # fits, held out, tests
