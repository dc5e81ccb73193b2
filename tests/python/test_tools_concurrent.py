"""Issue 21, item 9: one sweep at a time per --out (a second is refused in one line), temporary
names unique to their writer, and nothing left in TMPDIR after success, failure or Ctrl-C."""

import json
import os
import signal
import subprocess
import sys
import time

from tools_helpers import FMU, tools

ARGS = ["--from", "300", "--to", "1500", "--seconds", "0.4", "--bins", "40"]


def _env(tmpdir):
    tmpdir.mkdir(exist_ok=True)
    return {**os.environ, "TMPDIR": str(tmpdir), "PYTHONUNBUFFERED": "1"}


def _sweep(out, tmpdir, *extra):
    return subprocess.Popen([sys.executable, "-m", "gearmesh", "sweep", *ARGS, "--fmu", str(FMU), "--quiet",
                             "--out", str(out), *extra], env=_env(tmpdir), stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)


def _left(tmpdir):
    return sorted(p.name for p in tmpdir.iterdir())


def _no_temporary_case_files(out):
    cases = out / "cases"
    return [p.name for p in cases.iterdir() if not p.name.endswith(".csv")] if cases.exists() else []


def test_a_second_sweep_into_a_busy_out_is_refused_in_one_line(tmp_path, capsys):
    from gearmesh.runner import out_lock

    out = tmp_path / "sweep"
    with out_lock(out, "sweep"):
        assert tools(["sweep", "--loads", "300", *ARGS, "--serial", "--out", str(out)]) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and f"--out {out} is in use by another gearmesh-tools sweep (pid {os.getpid()}" \
            in err, err
        assert not (out / "cases").exists() or not any((out / "cases").iterdir())
    # Free again: the sweep runs.
    assert tools(["sweep", "--loads", "300", *ARGS, "--serial", "--out", str(out)]) == 0


def test_four_sweeps_at_once_compute_each_case_once_and_leave_nothing(tmp_path):
    out, tmpdir = tmp_path / "sweep", tmp_path / "tmp"
    procs = [_sweep(out, tmpdir, "--loads", "300,500", "--serial") for _ in range(4)]
    done = [(p.wait(timeout=300), *p.communicate()) for p in procs]
    ok = [d for d in done if d[0] == 0]
    assert ok, done
    computed = 0
    for rc, so, se in done:
        if rc == 0:
            computed += int(so.split("computed ")[1].split()[0].rstrip(","))
        else:
            assert rc == 2 and se.count("\n") == 1 and "is in use by another gearmesh-tools sweep" in se, se
    assert computed == 2, done
    assert len(json.loads((out / "sweep.json").read_text())["cases"]) == 2
    assert _no_temporary_case_files(out) == []
    assert _left(tmpdir) == []


def test_unique_temporary_names(tmp_path):
    # A writer's temporary file of the same case (another process, or one that was killed)
    # is neither taken over nor removed.
    out = tmp_path / "sweep"
    assert tools(["sweep", "--loads", "300", *ARGS, "--serial", "--out", str(out)]) == 0
    (key,) = json.loads((out / "sweep.json").read_text())["computed"]
    (out / "cases" / f"{key}.csv").unlink()
    foreign = out / "cases" / f"{key}.tmp"
    foreign.write_text("another writer's half-written case\n")
    assert tools(["sweep", "--loads", "300", *ARGS, "--serial", "--out", str(out)]) == 0
    assert foreign.read_text() == "another writer's half-written case\n"
    assert (out / "cases" / f"{key}.csv").exists()


def test_nothing_left_in_tmpdir_after_success_and_failure_on_a_local_cluster(tmp_path):
    out, tmpdir = tmp_path / "sweep", tmp_path / "tmp"
    p = _sweep(out, tmpdir, "--loads", "300", "--workers", "1")
    so, se = p.communicate(timeout=300)
    assert p.returncode == 0, se
    assert _left(tmpdir) == []
    # A case the FMU refuses on the worker: one line, exit 2, nothing left.
    p = _sweep(tmp_path / "bad", tmpdir, "--loads", "300", "--workers", "1", "--set", "d_a1=0.5")
    so, se = p.communicate(timeout=300)
    assert p.returncode == 2 and se.count("\n") == 1, se
    assert _left(tmpdir) == [] and _no_temporary_case_files(tmp_path / "bad") == []
    p = _sweep(tmp_path / "bad", tmpdir, "--loads", "300", "--serial", "--set", "d_a1=0.5")
    so, se = p.communicate(timeout=300)
    assert p.returncode == 2 and se.count("\n") == 1, se
    assert _left(tmpdir) == [] and _no_temporary_case_files(tmp_path / "bad") == []


def _interrupt(tmp_path, name, started, *extra):
    out, tmpdir = tmp_path / name, tmp_path / f"tmp_{name}"
    p = _sweep(out, tmpdir, "--loads", "300,400,500,600,700,800", "--seconds", "8", *extra)
    t0 = time.monotonic()
    # Interrupted while it computes: once the FMU is unpacked for the cases (serial) or the
    # cluster's folder is made.
    while not any(n.startswith(started) for n in (_left(tmpdir) if tmpdir.exists() else [])):
        assert p.poll() is None and time.monotonic() - t0 < 120, p.communicate()
        time.sleep(0.1)
    time.sleep(2)
    p.send_signal(signal.SIGINT)
    so, se = p.communicate(timeout=120)
    assert p.returncode == 130 and "interrupted" in se, (p.returncode, se)
    assert _left(tmpdir) == []
    assert _no_temporary_case_files(out) == []


def test_nothing_left_after_ctrl_c_serial(tmp_path):
    _interrupt(tmp_path, "serial", "gearmesh-fmu-", "--serial")


def test_nothing_left_after_ctrl_c_on_a_local_cluster(tmp_path):
    _interrupt(tmp_path, "dask", "gearmesh-dask-", "--workers", "1")
