"""One self-contained HTML page for a preset or parameter set: the calculated parameters,
the static figures, the resonance curve of a run-up and the K_v comparison, every plot
embedded as a PNG data URI (the page loads nothing else)."""

from __future__ import annotations

import base64
import datetime as _dt
import html
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from . import commands
from .config import ParamValue, show
from .fmu import CALCULATED, GearMeshFMU

__all__ = ["report"]

_STYLE = """
body { font-family: sans-serif; max-width: 1100px; margin: 1.5em auto; color: #222; }
table { border-collapse: collapse; margin: 0.5em 0 1.5em; }
td, th { border: 1px solid #bbb; padding: 2px 8px; text-align: left; font-size: 0.9em; }
img { max-width: 100%; border: 1px solid #ddd; }
h2 { border-bottom: 1px solid #ccc; margin-top: 1.6em; }
"""

# The page counts its figures that decoded (naturalWidth > 0) into <body data-figures>, so a
# headless browser's DOM dump shows whether they loaded.
_SCRIPT = """
window.addEventListener('load', function () {
  var imgs = document.querySelectorAll('img');
  var ok = 0;
  imgs.forEach(function (im) { if (im.complete && im.naturalWidth > 0) ok++; });
  document.body.setAttribute('data-figures', ok + ' of ' + imgs.length + ' loaded');
});
"""


_ISO_UNITS = {"c_prime": "N/(mm·µm)", "c_gamma_alpha": "N/(mm·µm)", "m_red": "kg/mm", "ft_ka_b": "N/mm",
              "f_pb": "µm", "f_falpha": "µm", "y_alpha": "µm", "c_a": "µm", "n_E1_rpm": "rpm"}


def _img(path: Path, alt: str) -> str:
    data = base64.b64encode(path.read_bytes()).decode()
    return f'<p><img alt="{html.escape(alt)}" src="data:image/png;base64,{data}"></p>'


def _table(rows: Sequence[Sequence[str]], head: Sequence[str]) -> str:
    out = ["<table><tr>" + "".join(f"<th>{html.escape(h)}</th>" for h in head) + "</tr>"]
    for r in rows:
        out.append("<tr>" + "".join(f"<td>{html.escape(str(x))}</td>" for x in r) + "</tr>")
    return "\n".join(out + ["</table>"])


def report(fmu: GearMeshFMU, params: Mapping[str, ParamValue], preset_name: str, out: Path | str,
           load: float, static_loads: Sequence[float], n_from: float, n_to: float, seconds: float,
           step: float | None = None, progress: bool = True, **iso: Any) -> Path:
    """Runs static, runup and kv into out/report_files and writes out/report.html."""
    out = Path(out)
    work = out / "report_files"
    st = commands.static(params, static_loads, work / "static")
    commands.iso_inputs(fmu, params, load, **iso)  # bad ISO inputs fail before the run-up
    curve = commands.runup_curve(fmu, params, load, n_from, n_to, seconds, step, None, progress)
    ru = commands.runup(fmu, params, load, n_from, n_to, seconds, work / "runup", curve=curve)
    kv = commands.kv(fmu, params, load, n_from, n_to, seconds, work / "kv", curve=curve, **iso)
    var = fmu.variables
    set_rows = [(n, show(var[n], float(v)) if not isinstance(v, str) and var[n].type == "Real" else str(v))
                for n, v in params.items()]
    calc = ru["calculated"]
    calc_rows = [(n, show(var[n], calc[n]) if var[n].type == "Real" else f"{calc[n]:g}") for n in CALCULATED]
    calc_rows.append(("F_nom", show(var["F_nom"], calc["F_nom"])))
    load_rows = [(f"{x['load_N_per_mm']:g}", f"{x['eps_t']:.4f}", f"{x['c_gamma']:.3f}", f"{x['ste_pp_um']:.3f}",
                  f"{x['fourier'][0]:.3f}") for x in st["loads"]]
    iso_d = kv["iso"]
    iso_rows = [(k, f"{v:.5g}" if isinstance(v, float) else str(v), _ISO_UNITS.get(k, ""), kv["sources"].get(k, ""))
                for k, v in iso_d.items()]
    parts = [
        "<!DOCTYPE html><html><head><meta charset='utf-8'>",
        f"<title>GearMesh report: {html.escape(preset_name)}</title><style>{_STYLE}</style>",
        f"<script>{_SCRIPT}</script></head><body>",
        f"<h1>GearMesh report: preset <code>{html.escape(preset_name)}</code></h1>",
        f"<p>Made {_dt.datetime.now(_dt.timezone.utc):%Y-%m-%d %H:%M} UTC from {html.escape(fmu.path.name)} "
        f"(GUID {html.escape(fmu.md.guid)}). Parameters not listed keep the FMU's start values.</p>",
        "<h2>Parameters set</h2>",
        _table(set_rows, ["name", "value"]) if set_rows else "<p>none (the FMU's defaults)</p>",
        f"<h2>Calculated parameters at {load:g} N/mm</h2>",
        _table(calc_rows, ["name", "value"]),
        "<h2>Static analyses</h2>",
        _table(load_rows, ["F/b (N/mm)", "ε_t", "c̃_γ (N/(mm·µm))", "STE p-p (µm)", "C_1/C_0 of ŝ"]),
        _img(work / "static" / "static.png", "static figures"),
        f"<h2>Resonance curve: run-up {n_from:g} → {n_to:g} rpm in {seconds:g} s at {load:g} N/mm</h2>",
        f"<p>n_E1 = {ru['n_E1_rpm']:.1f} rpm; peak V_Σ,max = {ru['peak_V_Sigma_max']:.3f} at "
        f"{ru['peak_rpm']:.0f} rpm (N = {ru['peak_N']:.3f}).</p>",
        _img(work / "runup" / "runup.png", "resonance curve"),
        "<h2>ISO 6336-1 method B K_v beside the simulated V_Σ,max</h2>",
        f"<p>max K_v (ISO) = {kv['max_K_v_ISO']:.3f}, max V_Σ,max (simulated) = {kv['max_V_Sigma_max']:.3f}.</p>",
        _img(work / "kv" / "kv.png", "K_v comparison"),
        _table(iso_rows, ["ISO 6336-1 quantity", "value", "unit", "source"]),
        "</body></html>",
    ]
    out.mkdir(parents=True, exist_ok=True)
    page = out / "report.html"
    page.write_text("\n".join(parts), encoding="utf-8")
    return page
