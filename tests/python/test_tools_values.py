"""Issue 21, item 7: values the tools cannot use are refused, naming the argument the user
gave and the range the tools support; numbers in messages are short (6 significant digits)."""

import pytest

from tools_helpers import FMU, tools


@pytest.mark.parametrize("argv, words", [
    (["runup", "--seconds", "0.2", "--step", "0"], ["--step", "positive"]),
    (["runup", "--seconds", "0.2", "--step=-1e-4"], ["--step", "positive"]),
    (["kv", "--seconds", "0.2", "--step", "0"], ["--step", "positive"]),
    (["sweep", "--loads", "300", "--seconds", "0.2", "--step", "0", "--serial"], ["--step", "positive"]),
    (["run", "--step", "0"], ["--step", "positive"]),
    (["kv", "--grade", "99"], ["--grade 99", "1 to 12"]),
    (["kv", "--grade=-1"], ["--grade -1", "1 to 12"]),
    (["kv", "--grade", "0"], ["--grade 0", "1 to 12"]),
    (["kv", "--grade", "6.5"], ["--grade 6.5", "whole"]),
    (["kv", "--grade", "nan"], ["--grade nan", "1 to 12"]),
    (["kv", "--sigma-hlim", "0"], ["--sigma-hlim", "200", "2000"]),
    (["kv", "--sigma-hlim=-5"], ["--sigma-hlim", "200", "2000"]),
    (["kv", "--sigma-hlim", "nan"], ["--sigma-hlim", "200", "2000"]),
    (["kv", "--K-A", "0"], ["--K-A", "positive"]),
    (["kv", "--f-pb", "1e300um"], ["--f-pb", "1000 µm"]),
    (["kv", "--f-falpha", "inf"], ["--f-falpha", "1000 µm"]),
    (["report", "--C-a", "5000um"], ["--C-a", "1000 µm"]),
    (["runup", "--load", "1e9"], ["--load", "1e+09", "100000"]),
    (["steady", "--rpm", "650", "--load", "1e9"], ["--load", "1e+09", "100000"]),
    (["kv", "--load", "1e9"], ["--load", "1e+09", "100000"]),
    (["report", "--load", "1e9"], ["--load", "1e+09", "100000"]),
    (["sweep", "--loads", "300,1e9", "--serial"], ["--loads", "1e+09", "100000"]),
    (["static", "--load", "50,1e9"], ["--load", "1e+09", "100000"]),
    (["runup", "--seconds", "1e300"], ["--seconds 1e+300"]),
    (["runup", "--from", "1e300", "--to", "1e301"], ["--from", "1e+300"]),
])
def test_wrong_values_are_refused_naming_the_argument(capsys, tmp_path, argv, words):
    from gearmesh.cli import main

    try:
        rc = (tools([*argv, "--out", str(tmp_path / "o")]) if argv[0] != "run"
              else main([*argv, "--fmu", str(FMU)]))  # `run` has no --out, --quiet
    except SystemExit as e:  # argparse's own refusals
        rc = e.code
    err = capsys.readouterr().err
    assert rc == 2, err
    assert err.count("\n") == 1 and "Traceback" not in err, err
    for w in words:
        assert w in err, err
    assert "F_nom" not in err, err
    assert len(err) < 300 and "0000000000" not in err, err  # short numbers
