"""The command line of the engineer's tools: console script, python -m, one-line errors,
units and presets (issue: the engineer's tools)."""

import math
import subprocess
import sys

import pytest

from gearmesh import config
from gearmesh.config import ParameterError, parse_assignment
from tools_helpers import FMU, ROOT, tools

VENV_BIN = ROOT / ".venv" / "bin"


def test_console_script_and_python_m_gearmesh_run_and_refuse_a_bad_unit():
    script = VENV_BIN / "gearmesh-tools"
    assert script.exists(), "package.py installs the console script into .venv"
    r = subprocess.run([str(script), "--help"], capture_output=True, text=True)
    assert r.returncode == 0 and "runup" in r.stdout and "sweep" in r.stdout
    r = subprocess.run([sys.executable, "-m", "gearmesh", "runup", "--fmu", str(FMU), "--set", "C_a1=40rpm"],
                       capture_output=True, text=True, cwd="/")
    assert r.returncode == 2
    assert r.stderr.count("\n") == 1 and "does not fit" in r.stderr and "C_a1" in r.stderr


@pytest.mark.parametrize("argv, words", [
    (["runup", "--set", "Ca1=40um"], "not a parameter"),
    (["runup", "--set", "b=150rpm"], "does not fit"),
    (["runup", "--set", "C_a1=2mm"], "outside its range"),
    (["runup", "--set", "stiffness_model=linear"], "not one of"),
    (["runup", "--load", "-50"], "positive"),
    (["runup", "--from", "900", "--to", "500"], "must be below"),
    (["steady", "--rpm", "0"], "positive"),
    (["static", "--load", "50,-1"], "positive"),
    (["sweep", "--loads", "100", "--vary", "zeta"], "NAME=V1,V2"),
    (["kv", "--f-pb", "-3"], "µm"),
    (["runup", "--preset", "tractor"], "unknown preset"),
    (["runup", "--set", "d_a1=0.5"], "tip circles"),  # refused by the FMU at initialization
])
def test_bad_arguments_give_one_line_and_exit_code_2(capsys, argv, words):
    try:
        rc = tools(argv + ["--seconds", "0.2"] if argv[0] == "runup" else argv)
    except SystemExit as e:  # argparse's own refusals
        rc = e.code
    err = capsys.readouterr().err
    assert rc == 2
    assert err.count("\n") == 1 and words in err, err


def test_missing_fmu_gives_one_line(capsys, tmp_path):
    from gearmesh.cli import main

    assert main(["runup", "--fmu", str(tmp_path / "none.fmu")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "missing" in err


def test_display_units_of_set_and_the_model_description_agree(fmu):
    v = fmu.variables
    assert parse_assignment("C_a1=40um", v) == ("C_a1", pytest.approx(40e-6))
    assert parse_assignment("b = 150mm", v) == ("b", pytest.approx(0.150))
    assert parse_assignment("w1_start=600rpm", v) == ("w1_start", pytest.approx(600 * math.pi / 30))
    assert parse_assignment("alpha_n=20deg", v) == ("alpha_n", pytest.approx(math.radians(20)))
    assert parse_assignment("c_prime=14N/(mm·µm)", v) == ("c_prime", pytest.approx(14e9))
    assert parse_assignment("stiffness_model=wb_nonlinear", v) == ("stiffness_model", "wb_nonlinear")
    assert parse_assignment("corner_contact=false", v) == ("corner_contact", False)
    with pytest.raises(ParameterError):
        parse_assignment("z1=53.5", v)
    # Every DisplayUnit of modelDescription.xml is accepted with the inverse of its factor.
    seen = 0
    for unit in fmu.md.unitDefinitions:
        for du in unit.displayUnits:
            si, factor = config.UNITS[du.name]
            assert si == unit.name and factor * du.factor == pytest.approx(1.0, rel=1e-12), du.name
            seen += 1
    assert seen >= 8


@pytest.mark.parametrize("name", list(config.PRESETS))
def test_presets_initialize_with_the_numbers_their_sources_give(fmu, name):
    params = config.resolve_parameters(name, [], fmu.variables)
    s, c = fmu.start(200.0, 0.0, params=params)
    g = fmu.get(s, ["z1", "z2", "m_n", "alpha_n", "b", "x1", "x2"])
    s.freeInstance()
    want = {"locomotive": (53, 65, 12e-3, 0.150), "locomotive-wbhkp": (53, 65, 12e-3, 0.150),
            "nasa": (28, 28, 3.175e-3, 6.35e-3)}[name]
    assert (g["z1"], g["z2"]) == want[:2]
    assert g["m_n"] == pytest.approx(want[2]) and g["b"] == pytest.approx(want[3])
    assert g["alpha_n"] == pytest.approx(math.radians(20))
    # Contact ratio of standard gears in closed form (ISO 21771): ε_α = g_α / p_b.
    alpha = math.radians(20)
    r1, r2 = want[0] * want[2] / 2, want[1] * want[2] / 2
    rb1, rb2 = r1 * math.cos(alpha), r2 * math.cos(alpha)
    ga = (math.sqrt((r1 + want[2]) ** 2 - rb1 ** 2) + math.sqrt((r2 + want[2]) ** 2 - rb2 ** 2)
          - (r1 + r2) * math.sin(alpha))
    assert c["eps_alpha"] == pytest.approx(ga / (math.pi * want[2] * math.cos(alpha)), rel=1e-9)
