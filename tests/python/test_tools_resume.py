"""Issue 21, item 8: a resumed sweep (and ident's cache) counts a case as finished only if its
file verifies; a damaged, cut, emptied or older file is computed again and said so."""

import json
import shutil

import numpy as np
import pytest

from tools_helpers import FMU, read_csv, tools

ARGS = ["--loads", "300", "--from", "300", "--to", "1500", "--seconds", "0.4", "--bins", "40", "--serial"]


@pytest.fixture(scope="module")
def finished(tmp_path_factory):
    """A finished one-case sweep: its folder, the case file's bytes and sweep.csv's columns."""
    out = tmp_path_factory.mktemp("resume") / "sweep"
    assert tools(["sweep", *ARGS, "--out", str(out)]) == 0
    (key,) = json.loads((out / "sweep.json").read_text())["computed"]
    case = out / "cases" / f"{key}.csv"
    return out, case.read_bytes(), read_csv(out / "sweep.csv"), key


def _lines(b):
    return b.decode().splitlines(keepends=True)


def _data_lines(b):
    """The header and the data rows of a case file (without any completion record)."""
    return [x for x in _lines(b) if not x.startswith("#")]


DAMAGE = {
    "garbage": lambda b: bytes(range(256)) * 3,
    "empty": lambda b: b"",
    "cut mid-line": lambda b: b[: len(b) // 2 + 7],
    "cut at a line boundary": lambda b: "".join(_data_lines(b)[:21]).encode(),
    "header only": lambda b: _data_lines(b)[0].encode(),
    "a NaN row": lambda b: "".join(_data_lines(b)[:5] + ["600,0.5,nan\r\n"] + _lines(b)[6:]).encode(),
    "a 1e300 row": lambda b: "".join(_lines(b)[:5] + ["600,0.5,1e300\r\n"] + _lines(b)[6:]).encode(),
    "an edited value": lambda b: b.replace(b",", b",9", 3),
    "older, without a completion record": lambda b: "".join(_data_lines(b)).encode(),
}


@pytest.mark.parametrize("damage", list(DAMAGE))
def test_a_damaged_case_is_computed_again_and_reported(finished, tmp_path, capsys, damage):
    src, good, table, key = finished
    out = tmp_path / "sweep"
    shutil.copytree(src, out)
    case = out / "cases" / f"{key}.csv"
    case.write_bytes(DAMAGE[damage](good))
    capsys.readouterr()
    assert tools(["sweep", *ARGS, "--out", str(out)]) == 0
    cap = capsys.readouterr()
    s = json.loads((out / "sweep.json").read_text())
    assert s["skipped"] == [] and s["computed"] == [key], s
    assert [x["key"] for x in s["recomputed"]] == [key] and s["recomputed"][0]["why"]
    assert "did not verify" in cap.err and key in cap.err and "computed again" in cap.err, cap.err
    assert "1 of them again" in cap.out, cap.out
    if damage.startswith("older"):
        assert "older gearmesh-tools" in cap.err
    # The case is whole again, byte for byte, and sweep.csv has all 40 rows of it.
    assert case.read_bytes() == good
    again = read_csv(out / "sweep.csv")
    assert len(again["V_Sigma_max (1)"]) == 40
    np.testing.assert_array_equal(again["V_Sigma_max (1)"], table["V_Sigma_max (1)"])
    # Once more: now it verifies and is skipped.
    assert tools(["sweep", *ARGS, "--out", str(out)]) == 0
    s = json.loads((out / "sweep.json").read_text())
    assert s["skipped"] == [key] and s["computed"] == [] and s["recomputed"] == []


def test_a_finished_case_file_carries_its_completion_record(finished):
    _, good, _, _ = finished
    last = _lines(good)[-1]
    assert last.startswith("# complete: rows=40 sha256=") and last.endswith("\n")


IDENT_TASK = {"kind": "steady", "inp": {"model": "WBlin", "C_a_um": 50, "start": "diameter", "frac": 0.6,
                                        "zeta": 0.05}, "rpm": 900}


def test_ident_cache_verifies_too(tmp_path):
    from gearmesh.ident import run_tasks, task_key
    from gearmesh.runner import FmuBytes

    cache = tmp_path / "cases"
    (first,) = run_tasks([IDENT_TASK], FMU, cache, serial=True, progress=False)
    assert first["error"] is None and first["period"] >= 0
    path = cache / f"{task_key(IDENT_TASK, FmuBytes.read(FMU).sha)}.json"
    good = path.read_bytes()
    d = json.loads(good)
    older = json.dumps({"task": d["task"], "result": d["result"]}).encode()
    edited = good.replace(b'"period": ', b'"period": 1', 1)
    nan = json.dumps({**d, "result": {**d["result"], "c_tan": float("nan")}}).encode()
    for damaged in (b"", good[: len(good) // 2], b"\x00garbage\xff" * 20, older, edited, nan):
        path.write_bytes(damaged)
        said = []
        (res,) = run_tasks([IDENT_TASK], FMU, cache, serial=True, progress=False, log=said.append)
        assert len(said) == 1 and "did not verify" in said[0] and "computed again" in said[0], (damaged[:40], said)
        assert {k: v for k, v in res.items() if k not in ("cpu_s", "pid")} == \
            {k: v for k, v in first.items() if k not in ("cpu_s", "pid")}
        assert json.loads(path.read_bytes())["complete"]
    said = []
    run_tasks([IDENT_TASK], FMU, cache, serial=True, progress=False, log=said.append)
    assert said == []
