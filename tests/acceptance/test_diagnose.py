"""Diagnosis: residual statistics, the joint fit, folds, and hidden effects found blind.

The hidden-effect tests make SYNTHETIC material-point data with `calibration.synth` (the API
of `ionoheal synth`), with the effect's magnitude and the noise seed drawn at random within
the physical ranges below, run the diagnosis without telling it the effect, and check the
name of the first finding and its gain, under each noise kind of NOISE_KINDS; and pure
Johnson–Cook data under every noise kind must give (almost) no claim. The draws are
reproducible: they come from IONOHEAL_DIAGNOSE_SEED (default 2026) and the case's name; set
it to explore other draws.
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


def _draw(case: str) -> np.random.Generator:
    return np.random.default_rng([MASTER_SEED, zlib.crc32(case.encode())])


# The noise kinds of the hidden-effect tests (1 % relative noise in each, as measured data
# have): independent; plus a constant floor of 0.01-0.1 MPa (a load cell's resolution);
# correlated from point to point (AR(1) or moving average, lag-1 correlation 0.3-0.9, as
# filtering or resampling leaves), with a floor too.
NOISE_KINDS = ("relative", "floor", "correlated")


def _noise(kind: str, case: str) -> dict:
    rng = _draw(f"noise-{kind}-{case}")
    if kind == "relative":
        return {}
    out = {"noise_floor_MPa": float(rng.uniform(0.01, 0.1))}
    if kind == "correlated":
        out |= {"noise_correlation": float(rng.uniform(0.3, 0.9)),
                "noise_process": str(rng.choice(["ar1", "ma"]))}
    return out


def _dataset(material, seed: int, noise: dict | None = None, **kwargs) -> TensileDataset:
    curves = synthesize(material, CONDITION_SETS["diagnose"], noise=0.01, seed=seed,
                        **(noise or {}), **kwargs)
    return TensileDataset(Path("synthetic"), tuple(curves),
                          f"SYNTHETIC (tests/test_diagnose.py) noise {noise or 'relative'}")


def _record(record_property, d, noise: dict) -> None:
    """What a test found, for `pytest --junitxml` (docs/diagnose.md's tables come from it)."""
    record_property("noise", json.dumps(noise))
    record_property("findings", json.dumps([[f.effect, round(f.gain, 3)] for f in d.findings]))
    record_property("combined_gain", round(d.baseline.heldout_rmse_MPa
                                           / d.extended.heldout_rmse_MPa, 3))
    record_property("lag1_median", round(float(np.median([n.lag1 for n in d.noise])), 3))


# ------------------------------------------------------------------ hidden effects, blind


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


@pytest.mark.parametrize("kind", NOISE_KINDS)
@pytest.mark.parametrize("effect", sorted(HIDDEN))
def test_a_hidden_effect_is_named_first_with_gain(table7, effect, kind,
                                                  record_property) -> None:
    rng = _draw(effect)
    coefs = HIDDEN[effect](rng)
    noise = _noise(kind, effect)
    data = _dataset(table7.with_extension(effect, **coefs), int(rng.integers(2**31)), noise)
    d = diagnose(data, table7)
    assert d.findings, f"{effect} {coefs} {noise}: no finding"
    first = d.findings[0]
    _record(record_property, d, noise)
    assert first.effect == effect, (coefs, noise, [(f.effect, f.gain) for f in d.findings])
    assert first.gain >= 1.5, (coefs, noise, first.gain)


@pytest.mark.parametrize("kind", NOISE_KINDS)
def test_self_heating_of_tests_logged_isothermal_is_named_first(table7, kind,
                                                                 record_property) -> None:
    rng = _draw("self_heating")
    beta = float(rng.uniform(0.5, 0.9))  # the paper's inelastic heat fraction is 0.9
    heated = dataclasses.replace(table7, thermal=dataclasses.replace(table7.thermal,
                                                                     beta=beta))
    noise = _noise(kind, "self_heating")
    d = diagnose(_dataset(heated, int(rng.integers(2**31)), noise, thermal="adiabatic"),
                 table7)
    _record(record_property, d, noise)
    assert d.findings and d.findings[0].effect == "self_heating", (
        beta, noise, [(f.effect, f.gain) for f in d.findings])
    assert d.findings[0].gain >= 1.5
    # every test was adiabatic: the fitted fraction at the fastest rate is the one hidden
    fitted, rate_th = d.extended.fit.heating
    assert fitted / (1 + rate_th / 22.7) == pytest.approx(beta, abs=0.03)


@pytest.mark.parametrize("kind", NOISE_KINDS)
def test_an_effect_no_candidate_has_is_reported_unexplained(table7, kind,
                                                            record_property) -> None:
    """The data's modulus at 40 °C is 1.3-1.6x Table 2's: no candidate changes E with
    temperature alone, so what remains is named with its covariate."""
    rng = _draw("unexplained")
    el = table7.elasticity
    factor = float(rng.uniform(1.3, 1.6))
    stiff = dataclasses.replace(table7, elasticity=dataclasses.replace(
        el, E_Pa=(el.E_Pa[0], el.E_Pa[1] * factor, el.E_Pa[2])))
    noise = _noise(kind, "unexplained")
    d = diagnose(_dataset(stiff, int(rng.integers(2**31)), noise), table7)
    _record(record_property, d, noise)
    unexplained = [f for f in d.findings if f.effect == "unexplained"]
    assert unexplained, (factor, noise, [(f.effect, f.gain) for f in d.findings])
    assert unexplained[0].covariate in ("elastic_strain", "temperature")
    # no candidate models it, so none joins (a gain within the fold fits' wobble, 1.0007 for
    # self_heating on one draw, stays out): the model stays Johnson–Cook
    assert [f.effect for f in d.findings] == ["unexplained"]
    assert d.extended.fit.spec.extensions == ()


@pytest.mark.parametrize("kind", NOISE_KINDS)
def test_two_hidden_effects_are_both_found(table7, kind, record_property) -> None:
    rng = _draw("pair")
    rdm = HIDDEN["rate_dependent_modulus"](rng)
    ct = HIDDEN["continuous_transition"](rng)
    mat = (table7.with_extension("rate_dependent_modulus", **rdm)
           .with_extension("continuous_transition", **ct))
    noise = _noise(kind, "pair")
    d = diagnose(_dataset(mat, int(rng.integers(2**31)), noise), table7)
    _record(record_property, d, noise)
    names = [f.effect for f in d.findings]
    assert set(names[:2]) == {"rate_dependent_modulus", "continuous_transition"}, (
        rdm, ct, noise, names)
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
    noise = result["noise"]  # 1 % relative, independent: what the estimate must say
    assert not noise["correlated"] and abs(noise["lag1_median"]) < 0.2
    assert len(noise["per_curve"]) == len(CONDITION_SETS["diagnose"])
    assert 0.008 < np.median([c["relative"] for c in noise["per_curve"]]) < 0.012
    report = (out / "report.md").read_text()
    assert "No finding" in report and "No correlated noise found" in report
    assert (out / "residual_structure.png").stat().st_size > 10_000
    assert len((out / "log.jsonl").read_text().splitlines()) >= 6  # fits, held out, tests


# ------------------------------------------------------------------ no claim on null data

NULL_DATASETS = 20
NULL_CLAIMS_ALLOWED = 1  # at most 1 in 20 null datasets may claim anything


def _null_case(k: int) -> tuple[dict, int, int]:
    """Noise, points per curve and seed of null dataset k: the kinds in turn (relative only;
    floor plus relative; AR(1); moving average), each drawn at random: relative part 0.5-2 %,
    floor 0.01-0.1 MPa (the correlated kinds: in half the draws), lag-1 correlation 0.3-0.9,
    50-2000 points per curve (log-uniform)."""
    rng = _draw(f"null-{k}")
    kind = ("relative", "floor", "ar1", "ma")[k % 4]
    noise: dict = {"noise": float(rng.uniform(0.005, 0.02))}
    floor = float(rng.uniform(0.01, 0.1))
    if kind == "floor" or (kind != "relative" and rng.random() < 0.5):
        noise["noise_floor_MPa"] = floor
    if kind in ("ar1", "ma"):
        noise |= {"noise_correlation": float(rng.uniform(0.3, 0.9)), "noise_process": kind}
    points = int(round(10 ** rng.uniform(np.log10(50), np.log10(2000))))
    return noise, points, int(rng.integers(2**31))


def test_pure_johnson_cook_under_every_noise_kind_gives_at_most_one_claim_in_twenty(
        table7, record_property) -> None:
    """Blind diagnoses of NULL_DATASETS pure Johnson–Cook datasets (the `diagnose`
    conditions) with the noise drawn by _null_case: at most NULL_CLAIMS_ALLOWED of them may
    claim anything (an `unexplained` counts). docs/diagnose.md, "Noise", has the measured
    rate."""
    claims = []
    for k in range(NULL_DATASETS):
        noise, points, seed = _null_case(k)
        curves = synthesize(table7, CONDITION_SETS["diagnose"], seed=seed, n_points=points,
                            **noise)
        d = diagnose(TensileDataset(Path("synthetic"), tuple(curves), "SYNTHETIC null"),
                     table7)
        if d.findings:
            claims.append((k, noise, points, [(f.effect, f.covariate) for f in d.findings]))
    record_property("claims", json.dumps(claims))
    assert len(claims) <= NULL_CLAIMS_ALLOWED, claims
