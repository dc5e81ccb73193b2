"""Issue 21, item 6: what used to end in a traceback gives one line on stderr and exit code 2,
with what went wrong (the argument, the file, the address) and nothing else."""

import subprocess
import sys
import time
import zipfile

import pytest

from tools_helpers import FMU, ROOT, tools

SCRIPT = ROOT / ".venv" / "bin" / "gearmesh-tools"


def _one_line(capsys, argv, words):
    from gearmesh.cli import main

    rc = tools(argv) if argv[0] != "study" else main([*argv, "--fmu", str(FMU)])  # study has no --quiet
    err = capsys.readouterr().err
    assert rc == 2, err
    assert err.count("\n") == 1 and "Traceback" not in err, err
    for w in words:
        assert w in err, err
    assert len(err) < 400, err  # short numbers, not 300 digits
    return err


@pytest.mark.parametrize("argv, words", [
    (["runup", "--seconds", "1e12"], ["--seconds", "mesh cycles", "1e+06"]),
    (["kv", "--seconds", "1e12"], ["--seconds", "mesh cycles"]),
    (["sweep", "--loads", "300", "--seconds", "1e12", "--serial"], ["--seconds", "mesh cycles"]),
    (["couple", "--seconds", "1e12"], ["--seconds", "communication steps"]),
    (["runup", "--seconds", "30", "--step", "1e-9"], ["--step", "output samples"]),
    (["steady", "--rpm", "650", "--periods", "100000000"], ["--periods", "mesh cycles"]),
    (["steady", "--rpm", "650", "--settle", "1e9"], ["--settle", "mesh cycles"]),
    (["steady", "--rpm", "650", "--samples", "100000", "--periods", "1000"], ["--samples", "output samples"]),
])
def test_runs_beyond_the_stated_bounds_are_refused_before_they_start(capsys, tmp_path, argv, words):
    t0 = time.monotonic()
    _one_line(capsys, [*argv, "--out", str(tmp_path / "o")], words)
    assert time.monotonic() - t0 < 20


# Every command with --out, with arguments that keep it short.
OUT_COMMANDS = [
    ["runup", "--seconds", "0.2"],
    ["steady", "--rpm", "650", "--settle", "0.05", "--periods", "2"],
    ["static", "--load", "50"],
    ["kv", "--seconds", "0.2"],
    ["sweep", "--loads", "300", "--seconds", "0.2", "--serial"],
    ["report", "--seconds", "0.2", "--static-loads", "50"],
    ["couple", "--seconds", "0.01"],
    ["study", "--quick"],
    ["ident", "--quick", "--serial"],
]


@pytest.mark.parametrize("argv", OUT_COMMANDS, ids=lambda a: a[0])
def test_out_naming_an_existing_file_or_an_impossible_folder(capsys, tmp_path, argv):
    f = tmp_path / "a_file"
    f.write_text("not a folder")
    _one_line(capsys, [*argv, "--out", str(f)], ["--out", str(f), "not a folder"])
    assert f.read_text() == "not a folder"
    _one_line(capsys, [*argv, "--out", str(f / "x")], ["--out", str(f / "x")])


@pytest.mark.skipif(not (ROOT.anchor and __import__("os").path.isdir("/sys/kernel")), reason="no /sys")
def test_out_in_a_read_only_file_system(capsys):
    _one_line(capsys, ["runup", "--seconds", "0.2", "--out", "/sys/x"], ["--out /sys/x", "cannot create"])


def test_fmu_that_is_not_an_fmu(capsys, tmp_path):
    from gearmesh.cli import main

    junk = tmp_path / "junk.fmu"
    junk.write_bytes(b"this is no zip archive\n" * 10)
    empty_zip = tmp_path / "empty.fmu"
    with zipfile.ZipFile(empty_zip, "w") as z:
        z.writestr("hello.txt", "no model description")
    for path in (junk, empty_zip):
        for argv in (["runup", "--seconds", "0.2"], ["couple", "--seconds", "0.01"]):
            assert main([*argv, "--fmu", str(path), "--quiet", "--out", str(tmp_path / "o")]) == 2
            err = capsys.readouterr().err
            assert err.count("\n") == 1 and str(path) in err and "not an FMU" in err, err
    assert main(["couple", "--seconds", "0.01", "--ld-fmu", str(junk), "--fmu", str(FMU), "--quiet",
                 "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and str(junk) in err and "not an FMU" in err, err
    # The other FMU in place of GearMesh.
    assert main(["runup", "--seconds", "0.2", "--fmu", str(ROOT / "dist" / "LocoDrive.fmu"), "--quiet",
                 "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "not the GearMesh FMU" in err, err


def test_unreachable_scheduler_is_named_after_a_bounded_wait(tmp_path):
    t0 = time.monotonic()
    r = subprocess.run([str(SCRIPT), "sweep", "--loads", "300", "--seconds", "0.2", "--fmu", str(FMU), "--quiet",
                        "--scheduler", "tcp://127.0.0.1:1", "--out", str(tmp_path / "o")],
                       capture_output=True, text=True, timeout=120)
    wall = time.monotonic() - t0
    assert r.returncode == 2, r.stderr
    assert r.stderr.count("\n") == 1 and "Traceback" not in r.stderr, r.stderr
    assert "tcp://127.0.0.1:1" in r.stderr and "--scheduler" in r.stderr, r.stderr
    assert wall < 15, wall
    r = subprocess.run([sys.executable, "-m", "gearmesh", "sweep", "--loads", "300", "--fmu", str(FMU), "--quiet",
                        "--scheduler", "no-such-host.invalid:8786", "--out", str(tmp_path / "o")],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and "no-such-host.invalid" in r.stderr, r.stderr


def test_console_script_prints_no_traceback_for_a_huge_run(tmp_path):
    r = subprocess.run([str(SCRIPT), "runup", "--seconds", "1e12", "--fmu", str(FMU), "--out", str(tmp_path)],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and "Traceback" not in r.stderr, r.stderr
