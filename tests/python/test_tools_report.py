"""`report`: one self-contained HTML page that opens in headless Chromium with its images
loaded (Debian's chromium; installed with apt-get when missing and this runs as root)."""

import json
import os
import re
import shutil
import subprocess
import tempfile

import pytest

from tools_helpers import tools

FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
         "--disable-component-update", "--disable-sync", "--no-first-run"]


def chromium():
    """Path of Debian's chromium; installs it when missing and possible, else skips."""
    found = shutil.which("chromium")
    if found:
        return found
    if os.geteuid() != 0 or not shutil.which("apt-get"):
        pytest.skip("chromium is missing and cannot be installed here (needs root and apt-get)")
    env = dict(os.environ, DEBIAN_FRONTEND="noninteractive")
    try:
        subprocess.run(["apt-get", "update", "-qq"], env=env, check=True, capture_output=True, timeout=300)
        subprocess.run(["apt-get", "install", "-y", "-qq", "chromium"], env=env, check=True,
                       capture_output=True, timeout=600)
    except (subprocess.SubprocessError, OSError) as e:
        pytest.skip(f"chromium is missing and apt-get could not install it: {e}")
    found = shutil.which("chromium")
    if not found:
        pytest.skip("apt-get installed chromium but no chromium command was found")
    return found


@pytest.mark.parametrize("preset", ["locomotive-wbhkp"])
def test_report_is_one_page_that_opens_in_chromium_with_its_images(tmp_path, preset):
    out = tmp_path / "report"
    assert tools(["report", "--preset", preset, "--load", "300", "--static-loads", "100,400",
                  "--from", "200", "--to", "1600", "--seconds", "0.6", "--out", str(out)]) == 0
    page = out / "report.html"
    text = page.read_text(encoding="utf-8")
    # Self-contained: three embedded PNGs, no other source or link to load.
    imgs = re.findall(r'<img[^>]*src="([^"]*)"', text)
    assert len(imgs) == 3 and all(s.startswith("data:image/png;base64,") for s in imgs)
    assert not re.search(r'(?:src|href)="(?!data:)', text)
    # The numbers it shows are those of the runs: the preset's built-up wheel (C_R < 1).
    kv = json.loads((out / "report_files" / "kv" / "kv.json").read_text())
    assert kv["sources"]["C_R"] == pytest.approx(0.92, abs=0.005)
    assert f"{kv['max_K_v_ISO']:.3f}" in text and "wb_nonlinear" in text
    exe = chromium()
    with tempfile.TemporaryDirectory() as profile:
        r = subprocess.run([exe, *FLAGS, f"--user-data-dir={profile}", "--virtual-time-budget=5000",
                            "--dump-dom", page.as_uri()], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr[-2000:]
    # The page's load handler counts the images that decoded (naturalWidth > 0).
    body = re.search(r"<body[^>]*>", r.stdout)
    assert body is not None, r.stdout[:500]
    assert 'data-figures="3 of 3 loaded"' in body.group(0)
