"""ruff keeps python/ and tests/python/ clean (settings in pyproject.toml)."""

import subprocess
import sys

from tools_helpers import ROOT


def test_ruff_check_is_clean():
    r = subprocess.run([sys.executable, "-m", "ruff", "check", "--no-cache", "python", "tests/python"],
                       cwd=ROOT, capture_output=True, text=True)
    assert r.returncode == 0, r.stdout + r.stderr
    assert "All checks passed" in r.stdout


def test_mypy_finds_every_function_typed_and_consistent():
    # pyproject.toml [tool.mypy]: python/gearmesh, every function annotated.
    r = subprocess.run([sys.executable, "-m", "mypy", "--no-incremental"], cwd=ROOT, capture_output=True, text=True)
    assert r.returncode == 0, r.stdout + r.stderr
    assert "Success" in r.stdout
