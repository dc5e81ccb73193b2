"""Command line of the GearMesh tools (`gearmesh-tools`, or `python -m gearmesh`).

    gearmesh-tools runup  --load 500 --from 100 --to 1600 --seconds 30
    gearmesh-tools steady --load 50 --rpm 650
    gearmesh-tools static --load 50,200,700
    gearmesh-tools kv     --load 500 --grade 6
    gearmesh-tools sweep  --loads 200,500 --vary C_a1=20um,50um
    gearmesh-tools report --preset nasa
    gearmesh-tools couple --seconds 120 --step 1e-4

Every command takes --preset NAME (locomotive, locomotive-wbhkp, nasa), --set NAME=VALUE
with the FMU's parameter names and display units (C_a1=40um, b=150mm, w1_start=600rpm),
--out DIR and --fmu PATH. Older commands: run, study, accuracy, model-table.
"""

from __future__ import annotations

import argparse
import math
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any, NoReturn

from .config import PRESETS, RPM, ParameterError, default_fmu_path, parse_list, preset, resolve_parameters
from .limits import MAX_DEVIATION_UM, check_coupled_steps, check_load, check_positive, num

__all__ = ["main", "build_parser"]


class _Parser(argparse.ArgumentParser):
    """argparse with one-line errors."""

    def error(self, message: str) -> NoReturn:
        sys.stderr.write(f"{self.prog}: error: {message}\n")
        raise SystemExit(2)


def _um(text: str) -> float:
    """A deviation in µm: a number with an optional 'um'/'µm'."""
    t = text.strip()
    for suffix in ("µm", "um", "μm"):
        if t.endswith(suffix):
            t = t[: -len(suffix)]
    try:
        x = float(t)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a length in µm") from None
    if not math.isfinite(x) or not 0 <= x <= MAX_DEVIATION_UM:
        raise argparse.ArgumentTypeError(f"{text!r} must be a length in 0 … {MAX_DEVIATION_UM:g} µm")
    return x


def _common(p: argparse.ArgumentParser, out_default: str) -> None:
    p.add_argument("--preset", default="locomotive", metavar="NAME",
                   help=f"parameter set: {', '.join(PRESETS)} (default locomotive)")
    p.add_argument("--set", action="append", default=[], metavar="NAME=VALUE", dest="sets",
                   help="an FMU parameter, display units accepted: C_a1=40um, b=150mm (repeatable)")
    p.add_argument("--out", default=f"gearmesh-out/{out_default}", metavar="DIR", help="output folder")
    p.add_argument("--fmu", default=None, metavar="PATH", help="GearMesh.fmu (default dist/GearMesh.fmu)")
    p.add_argument("--quiet", action="store_true", help="no progress bars")


def _speeds(p: argparse.ArgumentParser, seconds: float) -> None:
    p.add_argument("--from", dest="n_from", type=float, default=None, metavar="RPM",
                   help="start speed of the pinion (default: the preset's range)")
    p.add_argument("--to", dest="n_to", type=float, default=None, metavar="RPM", help="end speed of the pinion")
    p.add_argument("--seconds", type=float, default=seconds, help=f"duration of the run-up, s (default {seconds:g})")
    p.add_argument("--step", type=float, default=None, help="output interval, s (default: one mesh period at --to)")


def _iso(p: argparse.ArgumentParser) -> None:
    g = p.add_argument_group("ISO 6336-1 method B inputs")
    g.add_argument("--grade", type=float, default=6.0, help="ISO 1328-1 accuracy grade for f_pb, f_fα (default 6)")
    g.add_argument("--f-pb", type=_um, default=None, metavar="UM", help="base pitch deviation f_pb, µm")
    g.add_argument("--f-falpha", type=_um, default=None, metavar="UM", help="profile form deviation f_fα, µm")
    g.add_argument("--y-alpha", type=_um, default=None, metavar="UM",
                   help="running-in allowance y_α = y_p, µm (default from f_pb and the material)")
    g.add_argument("--C-a", dest="c_a", type=_um, default=None, metavar="UM",
                   help="tip relief for B_k, µm (default: mean of C_a1, C_a2; C_ay without relief)")
    g.add_argument("--K-A", dest="k_a", type=float, default=1.0, help="application factor K_A (default 1)")
    g.add_argument("--sigma-hlim", type=float, default=1500.0, help="σ_Hlim, N/mm² (default 1500)")
    g.add_argument("--through-hardened", action="store_true",
                   help="y_α = 160 f_pb / σ_Hlim (default: case hardened, 0.075 f_pb ≤ 3 µm)")


def _iso_kwargs(a: argparse.Namespace) -> dict[str, Any]:
    return {"grade": a.grade, "f_pb": a.f_pb, "f_falpha": a.f_falpha, "y_alpha": a.y_alpha, "c_a": a.c_a,
            "k_a": a.k_a, "sigma_hlim": a.sigma_hlim, "case_hardened": not a.through_hardened}


def build_parser(prog: str = "gearmesh-tools") -> argparse.ArgumentParser:
    """The argument parser of all commands."""
    ap = _Parser(prog=prog, description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="cmd", required=True, parser_class=_Parser)

    r = sub.add_parser("runup", help="V_Σ,max against n1 and N through a speed range at one load")
    _common(r, "runup")
    r.add_argument("--load", type=float, default=None, metavar="N_PER_MM", help="F/b, N/mm (default: the preset's)")
    _speeds(r, 30.0)
    r.add_argument("--bins", type=int, default=None, help="speed bins of the curve (default up to 300)")

    s = sub.add_parser("steady", help="steady response at one load and speed over its period (Fig. 12)")
    _common(s, "steady")
    s.add_argument("--load", type=float, default=None, metavar="N_PER_MM")
    s.add_argument("--rpm", type=float, required=True, help="pinion speed, rpm")
    s.add_argument("--samples", type=int, default=100, help="samples per mesh period (default 100)")
    s.add_argument("--periods", type=int, default=12, help="mesh periods recorded (default 12)")
    s.add_argument("--settle", type=float, default=0.5, help="longest wait for the transient, s (default 0.5)")

    st = sub.add_parser("static", help="contact function, s and ŝ, ε_t and c̃_γ against load, Fourier")
    _common(st, "static")
    st.add_argument("--load", default="50,200,500,700", metavar="L1,L2,...", help="loads, N/mm")

    k = sub.add_parser("kv", help="ISO 6336-1 method B K_v beside the simulated V_Σ,max")
    _common(k, "kv")
    k.add_argument("--load", type=float, default=None, metavar="N_PER_MM")
    _speeds(k, 10.0)
    _iso(k)

    w = sub.add_parser("sweep", help="run-ups over loads × variants on dask.distributed (resumable)")
    _common(w, "sweep")
    w.add_argument("--loads", required=True, metavar="L1,L2,...", help="loads, N/mm")
    w.add_argument("--vary", action="append", default=[], metavar="NAME=V1,V2,...",
                   help="a parameter's values (repeatable: all combinations), e.g. C_a1=20um,50um")
    _speeds(w, 5.0)
    w.add_argument("--bins", type=int, default=120, help="speed bins per curve (default 120)")
    w.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="an existing dask scheduler, e.g. tcp://host:8786 (default: a local cluster)")
    w.add_argument("--workers", type=int, default=2, help="workers of the local cluster (default 2)")
    w.add_argument("--serial", action="store_true", help="run here, without dask")
    w.add_argument("--format", choices=("csv", "parquet"), default="csv", help="results file (default csv)")

    rp = sub.add_parser("report", help="one self-contained HTML page: parameters, static, run-up, K_v")
    _common(rp, "report")
    rp.add_argument("--load", type=float, default=None, metavar="N_PER_MM", help="load of the run-up and K_v")
    rp.add_argument("--static-loads", default="50,200,500,700", metavar="L1,L2,...")
    _speeds(rp, 10.0)
    _iso(rp)

    cp = sub.add_parser("couple", help="GearMesh coupled to LocoDrive: start-up from standstill, with and "
                                       "without tip relief (docs/COUPLING.md)")
    cp.add_argument("--set", action="append", default=[], metavar="NAME=VALUE", dest="sets",
                    help="a GearMesh parameter over the coupled case, display units accepted (repeatable)")
    cp.add_argument("--ld-set", action="append", default=[], metavar="NAME=VALUE", dest="ld_sets",
                    help="a LocoDrive parameter over the coupled case, e.g. v_set=60 (repeatable)")
    cp.add_argument("--seconds", type=float, default=None, help="simulated time, s (default 120)")
    cp.add_argument("--step", type=float, default=None, help="communication step, s (default 1e-4)")
    cp.add_argument("--scheme", default=None, help="coupling scheme: interpolate (default), hold-new, jacobi, "
                                                   "extrapolate")
    cp.add_argument("--out", default="gearmesh-out/couple", metavar="DIR", help="output folder")
    cp.add_argument("--fmu", default=None, metavar="PATH", help="GearMesh.fmu (default dist/GearMesh.fmu)")
    cp.add_argument("--ld-fmu", default=None, metavar="PATH", help="LocoDrive.fmu (default dist/LocoDrive.fmu)")
    cp.add_argument("--step-study", action="store_true",
                    help="instead: the communication-step study (coupling error against the step, every scheme)")
    cp.add_argument("--quiet", action="store_true", help="no progress bars")

    old = sub.add_parser("run", help="the default case at constant load and speed (calculated parameters)")
    old.add_argument("--fmu", default=None)
    old.add_argument("--load", type=float, default=500.0, help="specific load F/b, N/mm")
    old.add_argument("--rpm", type=float, default=600.0, help="pinion speed, rpm")
    old.add_argument("--time", type=float, default=0.2, help="simulated time, s")
    old.add_argument("--step", type=float, default=1e-4, help="communication step, s")
    sub.add_parser("model-table", help="the locomotive table of docs/MODEL.md (gearmesh static)")
    acc = sub.add_parser("accuracy", help="measured integration accuracy at the defaults")
    acc.add_argument("--fmu", default=None)
    sy = sub.add_parser("study", help="the paper's study: figures and CSV in docs/validation/")
    sy.add_argument("--fmu", default=None)
    sy.add_argument("--out", default=None, help="output folder (default docs/validation)")
    sy.add_argument("--quick", action="store_true", help="fewer loads and shorter run-ups")
    idn = sub.add_parser("ident", help="identify the paper's unstated inputs (docs/IDENTIFICATION.md), on dask")
    idn.add_argument("--fmu", default=None)
    idn.add_argument("--out", default=None, help="output folder (default docs/validation/ident)")
    idn.add_argument("--quick", action="store_true", help="a seeded handful of cases (about a minute)")
    idn.add_argument("--scheduler", default=None, metavar="ADDRESS", help="an existing dask scheduler")
    idn.add_argument("--workers", type=int, default=2, help="workers of the local cluster (default 2)")
    idn.add_argument("--serial", action="store_true", help="run here, without dask")
    idn.add_argument("--quiet", action="store_true", help="no progress bars")
    return ap


def _fmu_path(a: argparse.Namespace) -> Path:
    p = Path(a.fmu) if a.fmu else default_fmu_path()
    if not p.is_file():
        raise ParameterError(f"FMU {p} is missing: build it with python3 package.py --no-run (or give --fmu)")
    return p


def _gearmesh(fmu: Any) -> None:
    """ParameterError unless the FMU is GearMesh (--fmu naming LocoDrive, say)."""
    if "V_Sigma_max" not in fmu.vars or "z1" not in fmu.vars:
        raise ParameterError(f"--fmu {fmu.path}: model {fmu.md.modelName!r} is not the GearMesh FMU")


def _check_out(a: argparse.Namespace) -> None:
    """The --out folder of every command that writes one, checked before anything runs."""
    if getattr(a, "out", None) is None and a.cmd not in ("study", "ident"):
        return
    from .commands import check_out
    from .config import ROOT

    default = {"study": ROOT / "docs" / "validation", "ident": ROOT / "docs" / "validation" / "ident"}
    check_out(Path(a.out) if a.out is not None else default[a.cmd])


def ap_prog(a: argparse.Namespace) -> str:
    """The program name for messages: gearmesh-tools (or what main() was given)."""
    return str(getattr(a, "prog", "gearmesh-tools"))


def _run(a: argparse.Namespace) -> int:
    from .fmu import GearMeshFMU

    if a.cmd == "run":
        return _cmd_run(a)
    if a.cmd == "model-table":
        from .static import model_table
        print(model_table())
        return 0
    if a.cmd == "accuracy":
        from .accuracy import table
        with GearMeshFMU(_fmu_path(a)) as fmu:
            print(table(fmu))
        return 0
    _check_out(a)
    if a.cmd == "study":
        from .study import main as study
        study(a.fmu, a.out, a.quick)
        return 0
    if a.cmd == "ident":
        from .config import ROOT
        from .ident import study as ident_study

        if a.workers < 1:
            raise ParameterError("--workers must be at least 1")
        ident_study(Path(a.out) if a.out else ROOT / "docs" / "validation" / "ident", _fmu_path(a),
                    a.workers, a.scheduler, a.serial, a.quick, not a.quiet)
        return 0

    if a.cmd == "couple":
        return _cmd_couple(a)

    pr = preset(a.preset)
    path = _fmu_path(a)
    progress = not a.quiet
    from . import commands

    with GearMeshFMU(path) as fmu:
        _gearmesh(fmu)
        params = resolve_parameters(a.preset, a.sets, fmu.variables)
        load: float = pr.load
        if a.cmd in ("runup", "steady", "kv", "report") and a.load is not None:
            load = a.load
            check_load(load)
        n_from = getattr(a, "n_from", None)
        n_to = getattr(a, "n_to", None)
        n_from = pr.rpm_range[0] if n_from is None else n_from
        n_to = pr.rpm_range[1] if n_to is None else n_to
        out = Path(a.out)
        if a.cmd == "runup":
            r = commands.runup(fmu, params, load, n_from, n_to, a.seconds, out, a.step, a.bins, progress)
            print(f"n_E1 = {r['n_E1_rpm']:.1f} rpm; peak V_Σ,max = {r['peak_V_Sigma_max']:.3f} at "
                  f"{r['peak_rpm']:.0f} rpm (N = {r['peak_N']:.3f})")
            print(f"wrote {out / 'runup.png'}, {out / 'runup.csv'}, {out / 'runup.json'}")
        elif a.cmd == "steady":
            r = commands.steady(fmu, params, load, a.rpm, out, a.samples, a.periods, a.settle, progress)
            per = f"period {r['period_mesh_cycles']} mesh cycles" if r["periodic"] else "not periodic"
            print(f"{per}; V_Σ,max = {r['V_Sigma_max']:.3f}; separated {100 * r['separated_fraction']:.0f} %; "
                  f"realised c = {r['c_realised_N_per_mm_um']:.2f} N/(mm·µm), n_1s = {r['n_1s_rpm']:.0f} rpm")
            print(f"wrote {out / 'steady.png'}, {out / 'steady.csv'}, {out / 'steady.json'}")
        elif a.cmd == "static":
            loads = parse_list(a.load, "--load")
            r = commands.static(params, loads, out)
            for x in r["loads"]:
                print(f"{x['load_N_per_mm']:g} N/mm: ε_t = {x['eps_t']:.4f}, c̃_γ = {x['c_gamma']:.3f} N/(mm·µm), "
                      f"STE p-p = {x['ste_pp_um']:.3f} µm")
            print(f"wrote {out / 'static.png'}, {out / 'static.csv'}, {out / 'static.json'}")
        elif a.cmd == "kv":
            r = commands.kv(fmu, params, load, n_from, n_to, a.seconds, out, a.step, None, progress,
                            **_iso_kwargs(a))
            print(f"ISO n_E1 = {r['iso']['n_E1_rpm']:.1f} rpm, max K_v = {r['max_K_v_ISO']:.4g}; "
                  f"model n_E1 = {r['n_E1_model_rpm']:.1f} rpm, max V_Σ,max = {r['max_V_Sigma_max']:.4g}")
            print(f"wrote {out / 'kv.png'}, {out / 'kv.csv'}, {out / 'kv.json'}")
        elif a.cmd == "sweep":
            from .sweep import parse_vary, sweep

            loads = parse_list(a.loads, "--loads")
            for x in loads:
                check_load(x, "--loads")
            variants = parse_vary(a.vary, fmu.variables)
            if a.workers < 1:
                raise ParameterError("--workers must be at least 1")
            if a.bins < 2:
                raise ParameterError(f"--bins {a.bins} must be at least 2")
            step, _ = commands.runup_size(fmu, params, n_from, n_to, a.seconds, a.step)
            r = sweep(path, params, variants, loads, n_from, n_to, a.seconds, out, step, a.bins,
                      a.scheduler, a.workers, a.serial, a.format, progress)
            for x in r["recomputed"]:
                sys.stderr.write(f"{ap_prog(a)}: warning: {out / x['file']} did not verify: {x['why']}; "
                                 f"computed again\n")
            again = f" ({len(r['recomputed'])} of them again: their files did not verify)" if r["recomputed"] else ""
            print(f"{len(r['cases'])} cases: computed {len(r['computed'])}{again}, skipped {len(r['skipped'])} "
                  f"(finished before) on {r['scheduler']}")
            print(f"wrote {out / ('sweep.' + a.format)}, {', '.join(str(out / m) for m in r['maps'])}")
        elif a.cmd == "report":
            from .report import report

            for x in parse_list(a.static_loads, "--static-loads"):
                check_load(x, "--static-loads")
            page = report(fmu, params, a.preset, out, load, parse_list(a.static_loads, "--static-loads"),
                          n_from, n_to, a.seconds, a.step, progress, **_iso_kwargs(a))
            print(f"wrote {page}")
    return 0


def _cmd_couple(a: argparse.Namespace) -> int:
    from . import coupling
    from .config import parse_assignment
    from .fmu import FMU

    gm_path = _fmu_path(a)
    ld_path = Path(a.ld_fmu) if a.ld_fmu else coupling.default_ld_fmu_path()
    if not ld_path.is_file():
        raise ParameterError(f"FMU {ld_path} is missing: build it with python3 package.py --no-run (or give --ld-fmu)")
    gm_params: dict[str, Any] = {}
    ld_params: dict[str, Any] = {}
    for path, sets, params in ((gm_path, a.sets, gm_params), (ld_path, a.ld_sets, ld_params)):
        with FMU(path) as f:
            if path is gm_path:
                _gearmesh(f)
            for text in sets:
                name, value = parse_assignment(text, f.variables)
                params[name] = value
    scheme = a.scheme or coupling.DEFAULT_SCHEME
    if scheme not in coupling.SCHEMES:
        raise ParameterError(f"--scheme {scheme}: one of {', '.join(coupling.SCHEMES)}")
    if a.step_study:
        import json

        if a.seconds is not None:
            check_positive(a.seconds, "--seconds")
            import inspect

            h_ref = inspect.signature(coupling.step_study).parameters["h_ref"].default
            check_coupled_steps(a.seconds, h_ref, "--seconds (the reference run of the step study)")

        st = coupling.step_study(gm_path, ld_path, gm_params=gm_params, ld_params=ld_params,
                               **({"t_end": a.seconds} if a.seconds is not None else {}))
        out = Path(a.out)
        out.mkdir(parents=True, exist_ok=True)
        table = coupling.step_table(st)
        (out / "couple_steps.json").write_text(json.dumps(st, indent=1))
        (out / "couple_steps.md").write_text(table + "\n")
        print(table)
        print(f"wrote {out / 'couple_steps.md'}, {out / 'couple_steps.json'}")
        return 0
    seconds = coupling.STUDY_SECONDS if a.seconds is None else a.seconds
    step = coupling.STUDY_STEP if a.step is None else a.step
    check_positive(seconds, "--seconds")
    check_positive(step, "--step")
    check_coupled_steps(seconds, step)
    import warnings

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", coupling.CouplingStepWarning)
        r = coupling.startup_study(gm_path, ld_path, a.out, gm_params, ld_params, seconds, step, scheme,
                                 progress=not a.quiet)
    for text in dict.fromkeys(str(w.message) for w in caught if issubclass(w.category, coupling.CouplingStepWarning)):
        sys.stderr.write(f"warning: {text}\n")
    for name, pk in r["peaks"].items():
        marks = ", ".join(f"n_E1/{m['k']} = {m['n1_rpm']:.0f}"
                          + (f" (passage {m['passage_V_Sigma_max']:.2f} at {m['passage_at_rpm']:.0f})"
                             if "passage_V_Sigma_max" in m else "") for m in r["marks"][name])
        print(f"{name}: peak V_Σ,max = {pk['V_Sigma_max']:.3f} at {pk['at_rpm']:.0f} rpm ({pk['at_s']:.1f} s); "
              f"marks (rpm) {marks}")
    print(f"train at {r['v_end_m_s'] * 3.6:.1f} km/h after {r['seconds']:g} s; CPU "
          + ", ".join(f"{k} {v:.0f} s" for k, v in r["cpu_s"].items()))
    out = Path(a.out)
    print(f"wrote {out / 'couple.png'}, {out / 'couple_speed.csv'}, {out / 'couple_time.csv'}, {out / 'couple.json'}")
    return 0


def _cmd_run(a: argparse.Namespace) -> int:
    import numpy as np

    from .fmu import GearMeshFMU

    check_load(a.load)
    check_positive(a.rpm, "--rpm")
    check_positive(a.time, "--time")
    check_positive(a.step, "--step")
    from .limits import check_run_size

    with GearMeshFMU(_fmu_path(a)) as fmu:
        _gearmesh(fmu)
        check_run_size(fmu.parameter_value({}, "z1") * a.rpm / 60 * a.time, a.time / a.step,
                       f"--time {num(a.time)}", f"--time {num(a.time)} with --step {num(a.step)} s")
        s, c = fmu.start(a.load, a.rpm, stop_time=a.time)
        d = fmu.run(s, a.time, a.step)
        s.terminate()
        s.freeInstance()
    z1 = c["z1"]
    period = 2 * math.pi / z1  # mesh period in pinion angle
    phi = d["phi1"]
    # Steady state: the last 40 % of the run, whole mesh cycles only.
    k0 = int(np.searchsorted(d["time"], 0.6 * a.time))
    n_cycles = int((phi[-1] - phi[k0]) / period)
    k1 = int(np.searchsorted(phi, phi[k0] + n_cycles * period))
    f_mean = float(np.mean(d["F_mesh"][k0:k1])) if n_cycles > 0 else float("nan")
    print("GearMesh, default (locomotive) case: z1/z2 = %d/%d" % (c["z1"], c["z2"]))
    print("  eps_alpha        = %.4f" % c["eps_alpha"])
    print("  p_b              = %.3f mm" % (c["p_b"] * 1e3))
    print("  c_single_max     = %.3f N/(mm·µm)" % (c["c_single_max"] * 1e-9))
    print("  c_gamma          = %.3f N/(mm·µm)" % (c["c_gamma"] * 1e-9))
    print("  omega_s          = %.1f rad/s" % c["omega_s"])
    print("  n_E1             = %.1f rpm (main resonance)" % (c["n_E1"] / RPM))
    print("  load             = %.0f N/mm at %.0f rpm (N = %.3f), %.3f s" % (
        a.load, a.rpm, z1 * a.rpm * RPM / c["omega_s"], a.time))
    print("  mean F_mesh / F_nom over %d mesh cycles = %.5f" % (n_cycles, f_mean / c["F_nom"]))
    print("  V_Sigma_max (last mesh cycle)          = %.4f" % d["V_Sigma_max"][-1])
    print("  dsigma range (steady)  = %.3f .. %.3f µm" % (
        d["dsigma"][k0:].min() * 1e6, d["dsigma"][k0:].max() * 1e6))
    return 0


def _internal(e: BaseException) -> str:
    """One line for an exception the tools did not expect: its type, message and the
    innermost frame of the gearmesh package (set GEARMESH_TRACEBACK=1 for the traceback)."""
    import traceback

    frames = [f for f in traceback.extract_tb(e.__traceback__) if "gearmesh" in f.filename] or \
        traceback.extract_tb(e.__traceback__)
    where = f" at {Path(frames[-1].filename).name}:{frames[-1].lineno}" if frames else ""
    text = " ".join(str(e).split())
    return f"internal error (please report): {type(e).__name__}: {text[:300]}{where}"


def main(argv: Sequence[str] | None = None, prog: str = "gearmesh-tools") -> int:
    """Runs one command; bad arguments, refused parameters, files that cannot be read or
    written and unreachable schedulers give one line on stderr and exit code 2; an
    unexpected exception gives one line "internal error (please report)" and exit code 1
    (the traceback with GEARMESH_TRACEBACK=1)."""
    import os

    from .coupling import CouplingError
    from .fmu import ModelError

    ap = build_parser(prog)
    a = ap.parse_args(argv)
    a.prog = ap.prog
    try:
        return _run(a)
    except (ParameterError, ModelError, FileNotFoundError, CouplingError) as e:
        sys.stderr.write(f"{ap.prog}: error: {e}\n")
        return 2
    except OSError as e:  # a file that cannot be read or written, a full disk
        what = f"{e.strerror}: {e.filename}" if e.strerror and e.filename else (e.strerror or str(e))
        sys.stderr.write(f"{ap.prog}: error: {what}\n")
        return 2
    except MemoryError:
        sys.stderr.write(f"{ap.prog}: error: out of memory (give a shorter run)\n")
        return 2
    except RuntimeError as e:  # e.g. `gearmesh static` refused the parameters
        msg = str(e).strip().splitlines()
        sys.stderr.write(f"{ap.prog}: error: {msg[-1] if msg else type(e).__name__}\n")
        return 2
    except KeyboardInterrupt:
        sys.stderr.write(f"{ap.prog}: interrupted\n")
        return 130
    except Exception as e:
        if os.environ.get("GEARMESH_TRACEBACK"):
            raise
        sys.stderr.write(f"{ap.prog}: {_internal(e)}\n")
        return 1
