#!/usr/bin/env python3
"""Build and package GearMesh as an FMI 2.0 Co-Simulation FMU, validate it, run the default case.

    python3 package.py            # build dist/GearMesh.fmu and dist/LocoDrive.fmu, validate them,
                                  # run-up of the locomotive case
    python3 package.py --no-run   # build and validate only
    python3 package.py --platforms all   # linux64, win64 and aarch64-linux binaries in each FMU

Installs what it needs when it is missing, and says so: Debian's libclang-dev (bindgen, for
the FMI headers), a local virtual environment .venv with the packages of requirements.txt, and
the cross-linker of requirements-build.txt (cargo-zigbuild with Zig), which links the FMU
binary against the manylinux2014 baseline (GLIBC 2.17) so that it loads on older Linux hosts.
The binary is stripped, exports the FMI 2.0 functions only and carries no path of the build
machine; docs/PLATFORMS.md says why and how.

--platforms adds the Windows x86-64 (win64) and Linux aarch64 (aarch64-linux) binaries, built
in a Debian chroot that platforms/cross.py makes once (cached outside the repository) with
Debian's Rust, MinGW and aarch64 cross compilers (docs/PLATFORMS.md).
"""

import argparse
import hashlib
import os
import re
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent
VENV = ROOT / ".venv"
VENV_PY = VENV / "bin" / "python"
DIST = ROOT / "dist"
FMU = DIST / "GearMesh.fmu"
MODEL_ID = "GearMesh"
# The FMUs built from this repository: modelIdentifier, the cargo package and its library's
# file name, the model description's source and the documentation page (None: made from the
# model description alone).
MODELS = {
    "GearMesh": dict(package="gearmesh", lib="libgearmesh.so",
                     description=ROOT / "modelDescription" / "modelDescription.xml",
                     doc=ROOT / "docs" / "fmu" / "index.html"),
    "LocoDrive": dict(package="locodrive-fmu", lib="liblocodrive_fmu.so",
                      description=ROOT / "crates" / "locodrive-fmu" / "modelDescription.xml",
                      doc=None),
}


def say(msg):
    print(f"[package] {msg}", flush=True)


def run(cmd, **kw):
    say("$ " + " ".join(str(c) for c in cmd))
    subprocess.run([str(c) for c in cmd], check=True, **kw)


LIB_DIRS = ["/usr/lib", "/usr/lib64", "/usr/lib/x86_64-linux-gnu", "/usr/lib/aarch64-linux-gnu",
            "/usr/local/lib"]
# The names clang-sys (bindgen's loader) accepts: libclang.so, libclang-N.so, libclang.so.N,
# libclang-N.so.M. libclang-cpp.so.N is the C++ interface, which bindgen cannot load.
LIBCLANG_NAME = re.compile(r"^libclang(-[0-9][0-9.]*)?\.so(\.[0-9][0-9.]*)?$")


def find_libclang(dirs=None, env=None):
    """Path of a libclang that bindgen can load, or None: $LIBCLANG_PATH first, then the
    system's library directories (searched to any depth, as LLVM keeps it under llvm-N/lib)."""
    env = os.environ if env is None else env
    dirs = LIB_DIRS if dirs is None else dirs
    candidates = [Path(env["LIBCLANG_PATH"])] if env.get("LIBCLANG_PATH") else []
    candidates += [Path(d) for d in dirs]
    for d in candidates:
        if d.is_file() and LIBCLANG_NAME.match(d.name):
            return d
        if not d.is_dir():
            continue
        for p in sorted(d.rglob("libclang*.so*")):
            if LIBCLANG_NAME.match(p.name) and p.exists():
                return p
    return None


def ensure_libclang():
    found = find_libclang()
    if found:
        say(f"libclang: {found}")
        return
    say("libclang is missing (bindgen needs it for the FMI headers): installing Debian's libclang-dev")
    sudo = [] if os.geteuid() == 0 else ["sudo"]
    env = dict(os.environ, DEBIAN_FRONTEND="noninteractive")
    run(sudo + ["apt-get", "update", "-qq"], env=env)
    run(sudo + ["apt-get", "install", "-y", "-qq", "libclang-dev"], env=env)
    found = find_libclang()
    if not found:
        raise SystemExit("libclang-dev was installed but no loadable libclang was found; "
                         "set LIBCLANG_PATH to the directory that holds libclang.so")
    say(f"libclang: {found}")


def ensure_venv():
    """Creates .venv when it is missing, installs the pinned packages of requirements.txt
    when they changed (a hash of the file is kept in .venv) or fail to import, and the
    gearmesh tools of this checkout (editable: console script gearmesh-tools) when they are
    not installed from here."""
    if not VENV_PY.exists():
        say("creating the virtual environment .venv")
        run([sys.executable, "-m", "venv", VENV])
    req = ROOT / "requirements.txt"
    stamp = VENV / "requirements.sha256"
    want = hashlib.sha256(req.read_bytes()).hexdigest()
    probe = subprocess.run(
        [VENV_PY, "-c", "import fmpy, numpy, scipy, matplotlib, pytest, tqdm, dask.distributed, pyarrow, ruff, "
         "libcosimpy"],
        capture_output=True,
    )
    if probe.returncode != 0 or not stamp.exists() or stamp.read_text().strip() != want:
        say("installing the Python packages of requirements.txt into .venv")
        run([VENV_PY, "-m", "pip", "install", "-q", "--disable-pip-version-check", "-r", req])
        stamp.write_text(want + "\n")
    here = subprocess.run(
        [VENV_PY, "-c", "import gearmesh, pathlib, sys; "
         "sys.exit(0 if pathlib.Path(gearmesh.__file__).resolve().parents[2] == pathlib.Path(sys.argv[1]) else 1)",
         str(ROOT)],
        capture_output=True, cwd="/",
    )
    script = VENV / "bin" / "gearmesh-tools"
    if here.returncode != 0 or not script.exists():
        if VENV.is_symlink() and script.exists():
            # A .venv shared with another checkout keeps that checkout's tools (the tests put
            # this checkout's python/ first on sys.path anyway).
            say("the shared .venv (a symlink) has the gearmesh tools of another checkout: left so")
            return
        say("installing the gearmesh tools of this checkout into .venv (editable)")
        run([VENV_PY, "-m", "pip", "install", "-q", "--disable-pip-version-check", "--no-deps", "-e", ROOT])


def guid(text):
    """First 128 bits of SHA-256 of the description source, as a UUID (the same as build.rs)."""
    h = hashlib.sha256(text.encode("utf-8")).hexdigest()
    return "{%s-%s-%s-%s-%s}" % (h[0:8], h[8:12], h[12:16], h[16:20], h[20:32])


# manylinux2014's baseline: the oldest glibc the FMU binary may need (docs/PLATFORMS.md).
GLIBC_TARGET = "x86_64-unknown-linux-gnu.2.17"
RUST_TARGET = GLIBC_TARGET.rsplit(".", 2)[0]


def ensure_zigbuild():
    """cargo-zigbuild and Zig (both from PyPI) in .venv, pinned in requirements-build.txt."""
    if (VENV / "bin" / "cargo-zigbuild").exists() and subprocess.run(
            [VENV_PY, "-c", "import ziglang"], capture_output=True).returncode == 0:
        return
    say("installing the cross-linker of requirements-build.txt (cargo-zigbuild, ziglang) into .venv")
    run([VENV_PY, "-m", "pip", "install", "-q", "--disable-pip-version-check",
         "-r", ROOT / "requirements-build.txt"])


def cargo_home():
    return Path(os.environ.get("CARGO_HOME", Path.home() / ".cargo"))


def build_library():
    """The FMU binaries of every model of MODELS (one cargo invocation), linked for GLIBC 2.17
    by cargo-zigbuild; build paths remapped so that panic locations name no directory of this
    machine. Returns {modelIdentifier: path of the shared library}."""
    ensure_zigbuild()
    env = dict(os.environ)
    env["PATH"] = f"{VENV / 'bin'}{os.pathsep}{env.get('PATH', '')}"  # zig via `python -m ziglang`
    # Each registry's source directory is named after the registry's host: map it away too.
    sources = sorted((cargo_home() / "registry" / "src").glob("*"))
    # (rustc applies the last matching prefix, so the general ones come first.)
    remap = [f"--remap-path-prefix={cargo_home()}=/cargo", f"--remap-path-prefix={ROOT}=/gearmesh"]
    remap += [f"--remap-path-prefix={d}=/cargo/src" for d in sources]
    env["RUSTFLAGS"] = " ".join(filter(None, [env.get("RUSTFLAGS", "")] + remap))
    # Run from an empty directory of its own: Zig reports its library directory relative to
    # the working directory when that is an ancestor of it (.venv/... from the checkout, or
    # from /tmp for a checkout under /tmp), and bindgen, which runs in another directory, would
    # then miss Zig's C headers.
    import tempfile
    with tempfile.TemporaryDirectory(prefix="gearmesh-build-") as cwd:
        packages = [a for m in MODELS.values() for a in ("-p", m["package"])]
        run([VENV / "bin" / "cargo-zigbuild", "zigbuild", "--manifest-path", ROOT / "Cargo.toml",
             *packages, "--release", "--lib", "--target", GLIBC_TARGET], cwd=cwd, env=env)
    libs = {}
    for model_id, m in MODELS.items():
        lib = ROOT / "target" / RUST_TARGET / "release" / m["lib"]
        if not lib.exists():
            raise SystemExit(f"expected {lib} after the build")
        libs[model_id] = lib
    return libs


def source_date():
    """(Y, M, D, h, m, s) in UTC of the last commit, for generationDateAndTime and the zip
    entries, so that the same commit packages to the same bytes; SOURCE_DATE_EPOCH wins, and
    outside a git checkout the model description's modification time is used."""
    import time
    epoch = os.environ.get("SOURCE_DATE_EPOCH")
    if not epoch:
        r = subprocess.run(["git", "log", "-1", "--format=%ct"], cwd=ROOT, capture_output=True, text=True)
        epoch = r.stdout.strip() if r.returncode == 0 and r.stdout.strip() else None
    if not epoch:
        epoch = (ROOT / "modelDescription" / "modelDescription.xml").stat().st_mtime
    return time.gmtime(int(float(epoch)))[:6]


def cargo_version():
    for line in (ROOT / "Cargo.toml").read_text(encoding="utf-8").splitlines():
        if line.startswith("version"):
            return line.split("=", 1)[1].strip().strip('"')
    return "unknown"


def packaged_description(source, date, model_id=MODEL_ID):
    """modelDescription.xml as packaged: the GUID of the source, and the generation tool and
    date (from the commit) added to the root element."""
    md = source.replace("@GUID@", guid(source))
    stamp = "%04d-%02d-%02dT%02d:%02d:%02dZ" % date
    extra = (f'\n  generationTool="{model_id} {cargo_version()} package.py (Rust, cargo-zigbuild)"'
             f'\n  generationDateAndTime="{stamp}"')
    if "generationTool=" not in md:
        md = md.replace('\n  guid="', extra + '\n  guid="', 1)
    return md


def variables_table(md_text):
    """HTML table of the variables, made from the model description itself."""
    import html
    import xml.etree.ElementTree as ET

    root = ET.fromstring(md_text)
    rows = ["<table>", "<tr><th>name</th><th>causality</th><th>type</th><th>unit (display)</th>"
            "<th>start</th><th>description</th></tr>"]
    for sv in root.iter("ScalarVariable"):
        t = list(sv)[0]
        unit = t.get("unit", "")
        if t.get("displayUnit"):
            unit += f" ({t.get('displayUnit')})"
        kind = t.tag if t.tag != "Enumeration" else f"Enumeration {t.get('declaredType')}"
        rows.append("<tr>" + "".join(f"<td>{html.escape(x)}</td>" for x in [
            sv.get("name"), sv.get("causality", "local"), kind, unit, t.get("start", ""),
            sv.get("description", "")]) + "</tr>")
    rows.append("</table>")
    items = []
    for st in root.iter("SimpleType"):
        for it in st.iter("Item"):
            items.append(f"<li><code>{st.get('name')}</code> {it.get('value')} = "
                         f"<code>{it.get('name')}</code>: {html.escape(it.get('description', ''))}</li>")
    if items:
        rows.append("<p>Enumeration items:</p><ul>" + "".join(items) + "</ul>")
    return "\n".join(rows)


def default_doc(model_id, md_text):
    """Documentation page of a model without its own: the description and the variables."""
    import html
    import xml.etree.ElementTree as ET

    desc = ET.fromstring(md_text).get("description", "")
    return (f"<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>{model_id}</title></head>\n"
            f"<body><h1>{model_id}</h1>\n<p>{html.escape(desc)}</p>\n"
            f"<h2>Variables</h2>\n{variables_table(md_text)}\n</body></html>\n")


# The FMI 2.0 platform folders package.py can fill, and the library's extension in each
# (docs/PLATFORMS.md: aarch64-linux is the FMI 3.0 platform tuple, which FMI 2.0.4+ names for
# platforms that 2.0 does not define).
PLATFORM_EXT = {"linux64": ".so", "win64": ".dll", "aarch64-linux": ".so"}
PLATFORM_ALIASES = {"aarch64": "aarch64-linux", "all": "linux64,win64,aarch64-linux"}


def parse_platforms(text):
    """The platform folders of a --platforms argument, linux64 always first."""
    names = []
    for word in text.split(","):
        for name in PLATFORM_ALIASES.get(word.strip(), word.strip()).split(","):
            if name not in PLATFORM_EXT:
                raise SystemExit(f"--platforms: unknown platform {name!r} "
                                 f"(known: {', '.join(PLATFORM_EXT)}, aarch64, all)")
            if name not in names:
                names.append(name)
    return ["linux64"] + [n for n in names if n != "linux64"]


def build_foreign(platforms):
    """The foreign binaries (win64, aarch64-linux) of every model, built in the chroot of
    platforms/cross.py: {platform: {modelIdentifier: path}}."""
    sys.path.insert(0, str(ROOT / "platforms"))
    import cross
    root = cross.ensure_chroot()
    out = {}
    for platform in platforms:
        cross.build(root, [m["package"] for m in MODELS.values()], platform)
        out[platform] = {}
        for model_id, m in MODELS.items():
            lib = cross.built_library(platform, m["lib"].removeprefix("lib").removesuffix(".so"))
            if not lib.exists():
                raise SystemExit(f"expected {lib} after the {platform} build")
            out[platform][model_id] = lib
    return out


def write_fmu(lib, model_id=MODEL_ID, foreign=None):
    """dist/<model_id>.fmu with the linux64 binary lib and the foreign ones
    ({platform: path}, in that order)."""
    m = MODELS[model_id]
    fmu = DIST / f"{model_id}.fmu"
    source = m["description"].read_text(encoding="utf-8")
    date = source_date()
    md = packaged_description(source, date, model_id)
    if m["doc"] is not None:
        doc = m["doc"].read_text(encoding="utf-8")
        doc = doc.replace("<!-- VARIABLES -->", variables_table(source))
    else:
        doc = default_doc(model_id, source)
    DIST.mkdir(exist_ok=True)
    tmp = fmu.with_suffix(".tmp")
    entries = [("modelDescription.xml", md.encode("utf-8"), 0o644),
               (f"binaries/linux64/{model_id}.so", lib.read_bytes(), 0o755)]
    entries += [(f"binaries/{platform}/{model_id}{PLATFORM_EXT[platform]}", path.read_bytes(), 0o755)
                for platform, path in (foreign or {}).items()]
    entries += [("documentation/index.html", doc.encode("utf-8"), 0o644)]
    with zipfile.ZipFile(tmp, "w", zipfile.ZIP_DEFLATED) as z:
        for name, data, mode in entries:
            info = zipfile.ZipInfo(name, date_time=date)
            info.compress_type = zipfile.ZIP_DEFLATED
            info.external_attr = (0o100000 | mode) << 16
            z.writestr(info, data)
    shutil.move(tmp, fmu)
    say(f"wrote {fmu.relative_to(ROOT)} ({fmu.stat().st_size // 1024} KiB)")
    return fmu


def validate(fmu=FMU):
    code = (
        "import sys\nfrom fmpy.validation import validate_fmu\n"
        f"problems = validate_fmu({str(fmu)!r})\n"
        "for p in problems: print('  problem:', p)\n"
        "sys.exit(1 if problems else 0)\n"
    )
    r = subprocess.run([VENV_PY, "-c", code])
    if r.returncode != 0:
        raise SystemExit(f"fmpy.validate_fmu found problems in dist/{fmu.name}")
    say(f"fmpy.validate_fmu: no problems in dist/{fmu.name}")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--no-run", action="store_true", help="do not run the default case after packaging")
    ap.add_argument("--platforms", default="linux64", metavar="LIST",
                    help="comma-separated platform folders: linux64 (the default, always built), "
                         "win64, aarch64-linux (or aarch64), or all; the foreign ones are built "
                         "in a Debian chroot made once (docs/PLATFORMS.md)")
    args = ap.parse_args()
    platforms = parse_platforms(args.platforms)
    ensure_libclang()
    ensure_venv()
    libs = build_library()
    foreign = build_foreign(platforms[1:]) if platforms[1:] else {}
    for model_id, lib in libs.items():
        validate(write_fmu(lib, model_id, {p: foreign[p][model_id] for p in platforms[1:]}))
    if not args.no_run:
        # The main job: the run-up of the default (locomotive) case, ending in a PNG.
        say("running the default case: run-up of the locomotive drive, 100 -> 1600 rpm in 30 s at 500 N/mm")
        run([VENV / "bin" / "gearmesh-tools", "runup", "--fmu", FMU, "--out", ROOT / "gearmesh-out" / "runup"])


if __name__ == "__main__":
    main()
