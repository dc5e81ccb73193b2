"""`sweep`: a local two-worker dask cluster gives the serial numbers; a resumed sweep
computes nothing twice."""

import json
import os

import numpy as np
import pyarrow.parquet as pq

from tools_helpers import read_csv, tools

ARGS = ["--from", "300", "--to", "1500", "--seconds", "0.4", "--bins", "40"]


def _table(path):
    d = read_csv(path)
    assert set(d["variant"]) == {"C_a1=20 µm", "C_a1=50 µm"}
    return np.column_stack([d["load (N/mm)"], d["n1 (rpm)"], d["N (1)"], d["V_Sigma_max (1)"]])


def test_two_worker_local_cluster_gives_the_serial_numbers(tmp_path):
    grid = ["--loads", "200,600", "--vary", "C_a1=20um,50um"]
    assert tools(["sweep", *grid, *ARGS, "--serial", "--out", str(tmp_path / "serial")]) == 0
    assert tools(["sweep", *grid, *ARGS, "--workers", "2", "--out", str(tmp_path / "dask")]) == 0
    a = json.loads((tmp_path / "serial" / "sweep.json").read_text())
    b = json.loads((tmp_path / "dask" / "sweep.json").read_text())
    assert len(a["computed"]) == len(b["computed"]) == 4
    assert a["worker_pids"] == [os.getpid()]
    assert b["scheduler"].startswith("local cluster") and os.getpid() not in b["worker_pids"]
    ta, tb = _table(tmp_path / "serial" / "sweep.csv"), _table(tmp_path / "dask" / "sweep.csv")
    assert ta.shape == (4 * 40, 4)
    np.testing.assert_array_equal(ta, tb)
    # Different variants and loads give different curves (the grid is not degenerate).
    v = ta[:, 3].reshape(4, 40)
    assert np.min([np.max(np.abs(v[i] - v[j])) for i in range(4) for j in range(i)]) > 1e-3
    assert len(a["maps"]) == 2 and all((tmp_path / "dask" / m).stat().st_size > 5000 for m in b["maps"])


def test_resumed_sweep_computes_nothing_twice(tmp_path):
    out = tmp_path / "sweep"
    assert tools(["sweep", "--loads", "300", *ARGS, "--serial", "--out", str(out)]) == 0
    first = json.loads((out / "sweep.json").read_text())
    assert len(first["computed"]) == 1 and first["skipped"] == []
    case = out / "cases" / f"{first['computed'][0]}.csv"
    stamp, content = case.stat().st_mtime_ns, case.read_bytes()
    # Interrupted and started again with more loads: only the new ones are computed.
    assert tools(["sweep", "--loads", "300,500", *ARGS, "--serial", "--out", str(out), "--format", "parquet"]) == 0
    second = json.loads((out / "sweep.json").read_text())
    t = pq.read_table(out / "sweep.parquet").to_pydict()
    assert second["skipped"] == first["computed"]
    assert len(second["computed"]) == 1 and second["computed"] != first["computed"]
    assert case.stat().st_mtime_ns == stamp and case.read_bytes() == content
    # Run once more: nothing left to compute; a changed speed range is a new case.
    assert tools(["sweep", "--loads", "300,500", *ARGS, "--serial", "--out", str(out)]) == 0
    assert json.loads((out / "sweep.json").read_text())["computed"] == []
    csv = read_csv(out / "sweep.csv")  # the same results, as CSV this time
    assert t["load (N/mm)"] == list(csv["load (N/mm)"]) and t["V_Sigma_max (1)"] == list(csv["V_Sigma_max (1)"])
    assert tools(["sweep", "--loads", "300", "--from", "310", *ARGS[2:], "--serial", "--out", str(out)]) == 0
    assert len(json.loads((out / "sweep.json").read_text())["computed"]) == 1


def test_existing_scheduler_by_address(tmp_path):
    # A cluster started elsewhere (here: in this process) and reached by --scheduler ADDRESS.
    import logging

    from dask.distributed import LocalCluster

    with LocalCluster(n_workers=1, threads_per_worker=1, processes=True, dashboard_address=None,
                      silence_logs=logging.ERROR) as cluster:
        args = ["sweep", "--loads", "400", *ARGS, "--scheduler", cluster.scheduler_address]
        assert tools([*args, "--out", str(tmp_path / "remote")]) == 0
    assert tools(["sweep", "--loads", "400", *ARGS, "--serial", "--out", str(tmp_path / "serial")]) == 0
    remote = json.loads((tmp_path / "remote" / "sweep.json").read_text())
    assert remote["scheduler"].startswith("tcp://") and len(remote["computed"]) == 1
    a, b = read_csv(tmp_path / "remote" / "sweep.csv"), read_csv(tmp_path / "serial" / "sweep.csv")
    np.testing.assert_array_equal(a["V_Sigma_max (1)"], b["V_Sigma_max (1)"])
