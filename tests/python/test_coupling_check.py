"""GearMesh coupled to LocoDrive with the motion ports swapped or a port mis-signed: LocoDrive
warns once with the likely cause (issue 21, item 5: 10 s ran swapped without a word); the
straight coupling gets no such warning."""

from __future__ import annotations

import pytest

from gearmesh.fmu import GearMeshFMU
from tools_helpers import FMU, ROOT

LD_FMU = ROOT / "dist" / "LocoDrive.fmu"
MOTION = ["phi1", "w1", "phi2", "w2"]


@pytest.fixture(scope="module")
def units():
    assert LD_FMU.is_file(), "dist/LocoDrive.fmu is missing: python3 package.py --no-run builds it"
    with GearMeshFMU(FMU) as gm, GearMeshFMU(LD_FMU) as ld:
        yield gm, ld


def coupled_warnings(units, connect, seconds=0.1, h=1e-4):
    """A Jacobi coupling at pinion speed 60 rad/s, GearMesh's motion handed to LocoDrive's
    inputs through `connect` (LocoDrive input name -> (GearMesh output name, sign)): the
    warnings LocoDrive logged and the statuses of its steps."""
    gm_f, ld_f = units
    gm_f.messages.clear()
    ld_f.messages.clear()
    gm, ld = gm_f.slave("gm"), ld_f.slave("ld")
    gm.setupExperiment(startTime=0.0)
    gm.setReal([gm_f.vr("w1_start")], [60.0])
    gm.enterInitializationMode()
    gm.exitInitializationMode()
    ld.setupExperiment(startTime=0.0)
    ld.enterInitializationMode()
    ld.setReal([ld_f.vr("command")], [0.1])

    def hand_over():
        out = dict(zip(MOTION, gm.getReal([gm_f.vr(n) for n in MOTION])))
        names = list(connect)
        ld.setReal([ld_f.vr(n) for n in names], [connect[n][1] * out[connect[n][0]] for n in names])

    hand_over()
    ld.exitInitializationMode()
    statuses, t = [], 0.0
    for _ in range(round(seconds / h)):
        t1, t2 = ld.getReal([ld_f.vr("T1"), ld_f.vr("T2")])
        gm.setReal([gm_f.vr("T1"), gm_f.vr("T2")], [t1, t2])
        gm.doStep(currentCommunicationPoint=t, communicationStepSize=h)
        statuses.append(ld.fmi2DoStep(ld.component, t, h, 1))
        t += h
        hand_over()
    gm.terminate()
    ld.terminate()
    gm.freeInstance()
    ld.freeInstance()
    return [m for st, _, m in ld_f.messages if st == 1], statuses


def test_a_swapped_coupling_is_warned_of_once_and_a_straight_one_is_not(units):
    straight = {n: (n, 1.0) for n in MOTION}
    warned, statuses = coupled_warnings(units, straight)
    assert not [w for w in warned if "port motion" in w], warned
    assert set(statuses) == {0}
    swapped = {"phi1": ("phi2", 1.0), "w1": ("w2", 1.0), "phi2": ("phi1", 1.0), "w2": ("w1", 1.0)}
    warned, statuses = coupled_warnings(units, swapped)
    coupling = [w for w in warned if "port motion" in w]
    assert len(coupling) == 1 and "the ports are likely swapped" in coupling[0], warned
    assert statuses.count(1) == 1 and set(statuses) == {0, 1}
    # Mis-signed, the quill drives the wheel backwards: GearMesh leaves its envelope after
    # 0.06 s; the warning comes at 2 ms.
    mis_signed = dict(straight, phi2=("phi2", -1.0), w2=("w2", -1.0))
    warned, _ = coupled_warnings(units, mis_signed, seconds=0.01)
    coupling = [w for w in warned if "port motion" in w]
    assert len(coupling) == 1 and "a port is likely mis-signed" in coupling[0], warned
