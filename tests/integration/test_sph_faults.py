"""Checkpoints, resume and fault stops.

A resumed run must repeat the uninterrupted one operation for operation; a fault must stop
the run with one line naming step, time, particle and quantity, after writing the state."""

import dataclasses
import json

import numpy as np
import pytest

import sph_impact.run as run_mod
from sph_impact import SimulationFaultError, run_case
from sph_impact.case import Body, ImpactCase, Numerics, resolve_material


def _small_case(end_us: float = 1.2) -> ImpactCase:
    """Aluminium cube into a rigid wall at 400 m/s: plasticity, contact, shocks (~100 steps)."""
    al = resolve_material("al2024_t351", None, "test", "material")
    from sph_impact.case import Wall

    cube = Body("cube", "box", al, center_m=(0, 0, 1.5e-3), size_m=(3e-3, 3e-3, 3e-3),
                velocity_m_s=(0, 0, -400.0), temperature_K=295.0)
    return ImpactCase("cube", 0.5e-3, end_us * 1e-6, (cube,),
                      walls=(Wall((0.0, 0.0, -0.05e-3), (0.0, 0.0, 1.0)),), friction=0.3,
                      analysis="none",
                      numerics=Numerics(checkpoint_every=15, history_every=3, frames=3))


def _flat(doc: dict, prefix: str = "") -> dict:
    out = {}
    for k, v in doc.items():
        if isinstance(v, dict):
            out.update(_flat(v, f"{prefix}{k}."))
        else:
            out[prefix + k] = v
    return out


def test_resumed_run_ends_as_the_uninterrupted_run(tmp_path, monkeypatch) -> None:
    case = _small_case()
    whole = run_case(case, tmp_path / "whole", progress=False)
    assert whole["steps"] > 40 and whole["energy"]["plastic_work_J"] > 0

    real_step = run_mod.step
    calls = {"n": 0}

    def failing_step(state, dt):
        calls["n"] += 1
        if calls["n"] == 38:  # between the checkpoints of steps 30 and 45
            raise KeyboardInterrupt("power cut")
        real_step(state, dt)

    monkeypatch.setattr(run_mod, "step", failing_step)
    with pytest.raises(KeyboardInterrupt):
        run_case(case, tmp_path / "cut", progress=False)
    monkeypatch.setattr(run_mod, "step", real_step)
    resumed = run_case(case, tmp_path / "cut", progress=False, resume=True)
    a, b = _flat(whole), _flat(resumed)
    assert a.keys() == b.keys()
    for key, value in a.items():
        if isinstance(value, float):
            # the brief's 1e-12; the same operations in the same order give 0 in practice
            assert b[key] == pytest.approx(value, rel=1e-12, abs=1e-300), key
        else:
            assert b[key] == value, key
    ha = np.loadtxt(tmp_path / "whole" / "history.csv", delimiter=",", skiprows=1)
    hb = np.loadtxt(tmp_path / "cut" / "history.csv", delimiter=",", skiprows=1)
    np.testing.assert_allclose(hb, ha, rtol=1e-12, atol=0)
    assert json.loads((tmp_path / "cut" / "result.json").read_text()) == resumed


def test_resume_refuses_another_case(tmp_path) -> None:
    case = _small_case(0.3)
    run_case(case, tmp_path, progress=False)
    other = dataclasses.replace(case, friction=0.1)
    with pytest.raises(ValueError, match="checkpoint is of another case"):
        run_case(other, tmp_path, progress=False, resume=True)


@pytest.mark.parametrize("fault, expected", [
    ("nan", r"step 4, t = [0-9.e-]+ us: particle \d+: e is not finite"),
    ("escape", r"step 4, t = .* us: particle \d+: position .* left the domain"),
    ("runaway", r"step 4, t = .* us: total energy: runaway, balance error"),
])
def test_fault_stops_the_run_with_a_message_and_a_checkpoint(tmp_path, monkeypatch, fault,
                                                               expected) -> None:
    real_step = run_mod.step

    def bad_step(state, dt):
        real_step(state, dt)
        if state.step == 4:
            k = int(np.flatnonzero(state.pid == 7)[0])
            if fault == "nan":
                state.e[k] = np.nan
            elif fault == "escape":
                state.x[k] += 1.0  # a metre away
            else:
                state.v *= 3.0  # nine times the kinetic energy
    monkeypatch.setattr(run_mod, "step", bad_step)
    with pytest.raises(SimulationFaultError, match=expected) as info:
        run_case(_small_case(0.5), tmp_path, progress=False)
    message = str(info.value)
    assert "\n" not in message
    if fault != "runaway":
        assert "particle 7:" in message
    assert (tmp_path / "fault_checkpoint.npz").is_file()
    assert not list(tmp_path.glob("*.tmp"))  # atomic writes leave no partial files


def test_a_checkpoint_without_the_network_fields_reads_as_no_network() -> None:
    """A checkpoint written without B and s_net (a build before the network) is read with
    the conformation I and zero network stress, what a material without a network keeps."""
    from sph_impact.bodies import build_state
    from sph_impact.state import from_arrays, to_arrays

    al = resolve_material("al2024_t351", None, "test", "material")
    st = build_state(ImpactCase("blob", 1e-3, 1e-6, (Body("b", "box", al,
                                                            size_m=(3e-3, 3e-3, 3e-3)),),
                                analysis="none"))
    arrays = {k: v for k, v in to_arrays(st).items() if k not in ("B", "s_net")}
    back = from_arrays(arrays)
    assert np.array_equal(back.B, np.tile(np.eye(3), (st.n, 1, 1)))
    assert np.array_equal(back.s_net, np.zeros((st.n, 3, 3)))
    assert np.array_equal(back.x, st.x)
