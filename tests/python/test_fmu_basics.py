"""The packaged FMU through fmpy: validation, constant-speed operation, step-size
independence, FMU state, the linear invariant and refusal of bad input."""

import math

import numpy as np
import pytest
from fmpy.fmi2 import FMICallException
from fmpy.validation import validate_fmu

from conftest import momentum_after_pulse
from gearmesh import RPM


def test_validate_fmu_finds_no_problem(fmu):
    assert validate_fmu(str(fmu.path)) == []


def test_model_description_declares_capabilities(fmu):
    cs = fmu.md.coSimulation
    assert cs.canHandleVariableCommunicationStepSize
    assert cs.canGetAndSetFMUstate and cs.canSerializeFMUstate
    assert not cs.canBeInstantiatedOnlyOncePerProcess
    assert not cs.needsExecutionTool


def test_constant_speed_and_load_mean_force_and_ratio(fmu):
    load, rpm = 300.0, 300.0  # N/mm; N = 0.24, away from resonances
    s, c = fmu.start(load, rpm)
    d = fmu.run(s, 0.4, 1e-4)
    s.freeInstance()
    f_nom = load * 1e3 * c["b"]
    assert abs(c["F_nom"] - f_nom) < 1e-9 * f_nom
    t2_over_rb2 = f_nom  # T2 = F_nom r_b2 by construction of the run
    k0 = np.searchsorted(d["time"], 0.2)
    mean_f = d["F_mesh"][k0:].mean()
    assert abs(mean_f / t2_over_rb2 - 1.0) < 5e-3, mean_f / t2_over_rb2
    # phi2/phi1 tends to z1/z2: the deviation is dsigma/(r_b2 phi1), shrinking as phi1 grows.
    ratio = c["z1"] / c["z2"]
    dev = np.abs(d["phi2"][1:] / d["phi1"][1:] - ratio)
    assert dev[-1] < 1e-5
    assert dev[-1] < dev[len(dev) // 10]
    # The mean speed stays at the start speed (balanced torques).
    assert abs(d["w1"][k0:].mean() / (rpm * RPM) - 1.0) < 1e-4


def _trajectory(fmu, h, t_end=0.05):
    s, _ = fmu.start(200.0, 700.0)
    d = fmu.run(s, t_end, h)
    s.freeInstance()
    return d


def test_communication_step_size_does_not_change_the_trajectory(fmu):
    fine = _trajectory(fmu, 1e-5)
    coarse = _trajectory(fmu, 1e-3)
    idx = np.arange(0, len(fine["time"]), 100)
    assert np.allclose(fine["time"][idx], coarse["time"], atol=1e-12)
    # With constant inputs the step sequence does not depend on the communication step.
    assert np.max(np.abs(fine["dsigma"][idx] - coarse["dsigma"])) < 1e-10
    assert np.max(np.abs(fine["phi1"][idx] - coarse["phi1"])) < 1e-9
    assert np.max(np.abs(fine["F_mesh"][idx] - coarse["F_mesh"])) < 1e-4 * fine["F_mesh"].max()


def test_fmu_state_get_set_and_serialize_continue_bit_identically(fmu):
    outs = ("phi1", "w1", "dsigma", "F_mesh", "V_Sigma_max")
    s, _ = fmu.start(200.0, 900.0)
    fmu.run(s, 0.01, 1e-4, outputs=outs)
    state = s.getFMUstate()
    ref = fmu.run(s, 0.02, 1e-4, outputs=outs, t0=0.01)
    s.setFMUstate(state)
    again = fmu.run(s, 0.02, 1e-4, outputs=outs, t0=0.01)
    blob = s.serializeFMUstate(state)
    s.freeFMUstate(state)
    s.freeInstance()
    # A new instance continues from the deserialized state.
    s2 = fmu.slave("restored")
    st2 = s2.deSerializeFMUstate(blob)
    s2.setFMUstate(st2)
    s2.freeFMUstate(st2)
    restored = fmu.run(s2, 0.02, 1e-4, outputs=outs, t0=0.01)
    s2.freeInstance()
    for o in outs:
        assert np.array_equal(ref[o], again[o]), o
        assert np.array_equal(ref[o], restored[o]), o
    assert np.ptp(ref["F_mesh"]) > 0  # the window is not trivially constant


def test_linear_invariant_after_a_torque_pulse(fmu):
    s, c = fmu.start(0.0, 300.0)
    p, f = momentum_after_pulse(fmu, s, c, 3e4, 20, 500)  # 2 ms pulse on the pinion
    assert max(f) > 1e3  # the pulse made the teeth work
    assert np.max(np.abs(p - p[0])) < 1e-9 * abs(p[0]), np.max(np.abs(p - p[0])) / abs(p[0])


def _slave_with(fmu, name, params):
    """A new slave with `params` set after setupExperiment; the FMU's log cleared before."""
    fmu.messages.clear()
    s = fmu.slave(name)
    s.setupExperiment(startTime=0.0)
    fmu.set_parameters(s, params)
    return s


def _errors(fmu):
    """The FMU's logged error messages (fmi2Error)."""
    return [m for st, _, m in fmu.messages if st == 3]


@pytest.mark.parametrize("name,value", [("z1", 3), ("m_n", 0.0), ("m_n", -0.012), ("b", math.nan)])
def test_invalid_parameters_are_refused_with_a_message(fmu, name, value):
    s = _slave_with(fmu, "bad", {name: value})
    with pytest.raises(FMICallException):
        s.enterInitializationMode()
        s.exitInitializationMode()
    errors = _errors(fmu)
    assert errors and name in errors[0] and "valid" in errors[0], fmu.messages
    # The failed instance is still usable for reset and can be freed.
    s.reset()
    s.freeInstance()


def test_do_step_before_initialization_is_an_error(fmu):
    fmu.messages.clear()
    s = fmu.slave("early")
    with pytest.raises(FMICallException):
        s.doStep(0.0, 1e-3)
    assert any("fmi2DoStep" in m and "state" in m for _, _, m in fmu.messages)
    s.freeInstance()


def test_several_instances_are_independent(fmu):
    """Two instances stepped alternately give exactly what each gives alone."""
    vr = [fmu.vr("F_mesh"), fmu.vr("dsigma")]
    alone = {}
    for load in (100.0, 500.0):
        s, _ = fmu.start(load, 300.0, name=f"alone{load}")
        alone[load] = fmu.run(s, 0.005, 1e-4, outputs=("F_mesh", "dsigma"))
        s.freeInstance()
    a, _ = fmu.start(100.0, 300.0, name="a")
    b, _ = fmu.start(500.0, 300.0, name="b")
    t, h = 0.0, 1e-4
    for k in range(50):
        a.doStep(t, h)
        b.doStep(t, h)
        t += h
        fa, da = a.getReal(vr)
        fb, db = b.getReal(vr)
        assert fa == alone[100.0]["F_mesh"][k + 1] and da == alone[100.0]["dsigma"][k + 1]
        assert fb == alone[500.0]["F_mesh"][k + 1] and db == alone[500.0]["dsigma"][k + 1]
    a.freeInstance()
    b.freeInstance()
    assert not np.array_equal(alone[100.0]["F_mesh"], alone[500.0]["F_mesh"])


def test_output_derivatives_for_every_real_output(fmu):
    """maxOutputDerivativeOrder = 1 holds for every Real output; dsigma's derivative agrees
    with the change of dsigma over a short step, F_mesh's with the change of F_mesh."""
    s, _ = fmu.start(300.0, 600.0)
    fmu.run(s, 2e-3, 1e-4, outputs=("dsigma",))
    outs = [v for v in fmu.md.modelVariables if v.causality == "output" and v.type == "Real"]
    ders = dict(zip((v.name for v in outs),
                    s.getRealOutputDerivatives([v.valueReference for v in outs], [1] * len(outs))))
    assert all(math.isfinite(x) for x in ders.values()), ders
    for name in ("V_Sigma_max", "F_mean"):  # piecewise constant by definition
        assert ders[name] == 0.0
    before = fmu.get(s, ["dsigma", "F_mesh"])
    h = 1e-7
    s.doStep(2e-3, h)
    after = fmu.get(s, ["dsigma", "F_mesh"])
    vr2 = [fmu.vr("dsigma"), fmu.vr("F_mesh")]
    d2 = dict(zip(("dsigma", "F_mesh"), s.getRealOutputDerivatives(vr2, [1, 1])))
    # The secant over h equals the mean of the end derivatives to O(h²) (trapezoidal rule).
    for name, rel in (("dsigma", 1e-5), ("F_mesh", 1e-3)):
        slope = (after[name] - before[name]) / h
        mean = 0.5 * (ders[name] + d2[name])
        assert abs(slope - mean) < rel * abs(mean), (name, slope, mean)
    s.freeInstance()


def test_v_sigma_follows_t2_at_once(fmu):
    """V_Sigma depends directly on T2 (declared so): a new T2 shows before the next step."""
    s, c = fmu.start(300.0, 600.0)
    fmu.run(s, 1e-3, 1e-4, outputs=("V_Sigma",))
    v0 = fmu.get(s, ["V_Sigma"])["V_Sigma"]
    s.setReal([fmu.vr("T2")], [2.0 * c["F_nom"] * c["r_b2"]])
    v1 = fmu.get(s, ["V_Sigma"])["V_Sigma"]
    assert abs(v1 / v0 - 0.5) < 1e-9, (v0, v1)
    s.freeInstance()


def test_status_kinds_not_provided_are_discarded(fmu):
    from fmpy.fmi2 import fmi2DoStepStatus, fmi2LastSuccessfulTime
    s, _ = fmu.start(300.0, 600.0)
    s.doStep(0.0, 1e-3)
    assert s.getRealStatus(fmi2LastSuccessfulTime) == 1e-3
    fmu.messages.clear()
    try:  # fmpy raises for statuses above fmi2Warning: the call must say fmi2Discard (2)
        s.getStatus(fmi2DoStepStatus)
        status = 0
    except FMICallException as e:
        status = e.status
    assert status == 2, status
    assert any("fmi2GetStatus" in m for _, _, m in fmu.messages)
    s.freeInstance()


def test_absurd_torque_and_long_steps_end_with_a_message(fmu):
    """The hangs of the trust issue: T1 = 1e12 N·m ends the first step with fmi2Error and
    a message in the model's terms; one fmi2DoStep of 100 s at nominal torques succeeds."""
    s, _ = fmu.start(500.0, 600.0)
    s.setReal([fmu.vr("T1")], [1e12])
    fmu.messages.clear()
    with pytest.raises(FMICallException):
        s.doStep(0.0, 1e-3)
    assert any(st == 3 and "fmi2DoStep" in m for st, _, m in fmu.messages), fmu.messages
    s.freeInstance()
    s, c = fmu.start(500.0, 600.0)
    s.doStep(0.0, 100.0)
    out = fmu.get(s, ["w1", "V_Sigma_max", "F_mesh"])
    assert abs(out["w1"] / (600.0 * RPM) - 1.0) < 1e-3, out
    assert all(math.isfinite(x) for x in out.values())
    s.freeInstance()


def test_constant_model_without_static_equilibrium_is_refused(fmu):
    fmu.messages.clear()
    with pytest.raises(Exception) as e:  # FMICallException, or the tools' error with the message
        fmu.start(500.0, 0.0, params={"stiffness_model": "constant", "c_prime": 1e3})
    errors = _errors(fmu)
    assert errors and "c_prime" in errors[-1], (fmu.messages, e.value)
    assert "static equilibrium" in errors[-1], errors[-1]


@pytest.mark.parametrize("case", ["m_n", "x2", "alpha_n", "a_w", "d_Ca1"])
def test_refusals_name_the_parameter_the_user_set(fmu, case):
    value = {"m_n": math.nan, "x2": -1.0, "alpha_n": math.radians(10.0), "a_w": 1e30,
             "d_Ca1": math.nan}[case]
    s = _slave_with(fmu, "refusal", {case: value})
    with pytest.raises(FMICallException):
        s.enterInitializationMode()
    errors = _errors(fmu)
    assert errors and errors[0].startswith(f"fmi2EnterInitializationMode: parameter {case} = "), errors
    s.freeInstance()
