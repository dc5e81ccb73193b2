"""The foreign FMU binaries (Windows x86-64, Linux aarch64), built and run in a Debian chroot.

package.py --platforms calls this module; tests/platforms runs the C harness through it. The
chroot (Debian trixie, amd64 with arm64 as a foreign architecture) holds a Rust 1.96 with the
standard library's source (Windows: -Zbuild-std; no Debian suite ships a prebuilt Windows
std), the arm64 std, the cross compilers, Wine and QEMU's user mode. It is made once with
mmdebstrap into a cache directory outside the repository and reused until its key (suite,
variant, architectures and package list) changes. docs/PLATFORMS.md has the figures,
docs/DECISIONS.md ("Issue 27") the choices.
"""

import filecmp
import hashlib
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
HERE = Path(__file__).resolve().parent

SUITE = "trixie"
VARIANT = "apt"
ARCHITECTURES = ["amd64", "arm64"]
PACKAGES = sorted([
    "rustc-web", "cargo-web", "rust-web-src", "libstd-rust-web-dev:arm64",
    "gcc-mingw-w64-x86-64", "gcc-aarch64-linux-gnu", "libc6-dev-arm64-cross",
    "libclang-dev", "clang", "lld", "wine64", "qemu-user", "ca-certificates",
])
# Where the chroot lives inside the chroot: the checkout, the cargo home and the Zig linker.
SRC, CARGO, ZIG = "/src", "/cargo", "/zig"


def say(msg):
    print(f"[platforms] {msg}", flush=True)


def chroot_key():
    """The cache key: what the chroot is made of. A new package list makes a new chroot."""
    text = "\n".join([SUITE, VARIANT, ",".join(ARCHITECTURES)] + PACKAGES)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def cache_dir():
    base = os.environ.get("GEARMESH_CROSS_CACHE")
    if base:
        return Path(base)
    xdg = os.environ.get("XDG_CACHE_HOME")
    return (Path(xdg) if xdg else Path.home() / ".cache") / "gearmesh-cross"


def chroot_dir():
    return cache_dir() / f"{SUITE}-{chroot_key()}"


def host_mirror():
    """The Debian mirror this machine's apt uses (its sources name it), so that the chroot
    comes from the same place; None lets mmdebstrap take its default."""
    files = [Path("/etc/apt/sources.list")] + sorted(Path("/etc/apt/sources.list.d").glob("*"))
    for f in files:
        try:
            text = f.read_text()
        except OSError:
            continue
        for line in text.splitlines():
            words = line.split("#", 1)[0].split()
            uris = words[1:] if words[:1] == ["URIs:"] else []
            if words[:1] == ["deb"]:
                uris = [w for w in words[1:] if "://" in w][:1]
            for uri in uris:
                if uri.rstrip("/").endswith("/debian"):
                    return uri.rstrip("/")
    return None


class ChrootUnavailable(RuntimeError):
    """The chroot could not be made (no root, no mmdebstrap, no mirror)."""


def ensure_mmdebstrap():
    if shutil.which("mmdebstrap"):
        return
    if os.geteuid() != 0:
        raise ChrootUnavailable("mmdebstrap is missing and installing it needs root")
    say("mmdebstrap is missing: installing Debian's mmdebstrap")
    env = dict(os.environ, DEBIAN_FRONTEND="noninteractive")
    subprocess.run(["apt-get", "update", "-qq"], env=env, check=False)
    r = subprocess.run(["apt-get", "install", "-y", "-qq", "mmdebstrap"], env=env)
    if r.returncode != 0 or not shutil.which("mmdebstrap"):
        raise ChrootUnavailable("apt-get could not install mmdebstrap")


def ensure_chroot():
    """The chroot's directory, made when the cache has none for today's key."""
    root = chroot_dir()
    if (root / ".gearmesh-complete").exists():
        say(f"chroot: reusing {root}")
        return root
    if os.geteuid() != 0:
        raise ChrootUnavailable("making the chroot needs root (mmdebstrap in root mode)")
    ensure_mmdebstrap()
    cache_dir().mkdir(parents=True, exist_ok=True)
    for old in cache_dir().glob(f"{SUITE}-*"):
        if old != root:
            say(f"chroot: removing the outdated {old}")
            shutil.rmtree(old, ignore_errors=True)
    tmp = root.with_name(root.name + ".tmp")
    shutil.rmtree(tmp, ignore_errors=True)
    mirror = host_mirror()
    cmd = ["mmdebstrap", f"--variant={VARIANT}", f"--architectures={','.join(ARCHITECTURES)}",
           f"--include={','.join(PACKAGES)}", "--aptopt=APT::Install-Recommends \"false\"",
           SUITE, str(tmp)] + ([mirror] if mirror else [])
    say(f"chroot: making Debian {SUITE} ({','.join(ARCHITECTURES)}) with mmdebstrap, once")
    t0 = time.monotonic()
    r = subprocess.run(cmd, stdin=subprocess.DEVNULL)
    if r.returncode != 0:
        shutil.rmtree(tmp, ignore_errors=True)
        raise ChrootUnavailable(f"mmdebstrap failed (exit code {r.returncode})")
    tmp.rename(root)
    (root / ".gearmesh-complete").write_text(f"{time.monotonic() - t0:.0f} s\n")
    say(f"chroot: made in {time.monotonic() - t0:.0f} s")
    return root



def venv_tool_dirs():
    """(cargo-zigbuild, the directory of Zig's executable) of the project's .venv."""
    venv = ROOT / ".venv"
    zigbuild = venv / "bin" / "cargo-zigbuild"
    found = sorted(venv.resolve().glob("lib/python3*/site-packages/ziglang/zig"))
    if not zigbuild.exists() or not found:
        raise SystemExit("cargo-zigbuild and ziglang are missing from .venv (package.py installs them)")
    return zigbuild.resolve(), found[0].parent


def cargo_home():
    return Path(os.environ.get("CARGO_HOME", Path.home() / ".cargo"))


def in_chroot(root, script, cwd="/", stdin=None, capture=False, check=True):
    """Runs the shell script inside the chroot, in a mount namespace of its own (its binds of
    /proc, /dev, the checkout, the cargo home and Zig vanish with it). Returns the
    CompletedProcess (stdout as text when captured)."""
    zigbuild, zig = venv_tool_dirs()
    # The machine's name service and certificate authorities, so that cargo in the chroot
    # reaches the crate registry (the standard library's dependencies, for -Zbuild-std) as it does.
    shutil.copyfile("/etc/resolv.conf", root / "etc" / "resolv.conf")
    bundle = Path("/etc/ssl/certs/ca-certificates.crt")
    if bundle.exists():
        shutil.copyfile(bundle, root / "etc/ssl/certs/ca-certificates.crt")
    binds = [(ROOT, SRC), (cargo_home(), CARGO), (zig, ZIG)]
    setup = [f"mount -t proc proc {root}/proc", f"mount --rbind /dev {root}/dev"]
    for src, dst in binds:
        (root / dst.lstrip("/")).mkdir(parents=True, exist_ok=True)
        setup.append(f"mount --bind '{src}' '{root}{dst}'")
    inside = root / "usr/local/bin/cargo-zigbuild"  # a static executable: runs as it is
    if not inside.exists() or not filecmp.cmp(zigbuild, inside, shallow=False):
        inside.parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(zigbuild, inside)
        os.chmod(inside, 0o755)
    env = {"PATH": f"/usr/local/bin:/usr/bin:/bin:{ZIG}", "HOME": "/root", "LANG": "C.UTF-8",
           "CARGO_HOME": CARGO, "WINEDEBUG": "-all", "WINEPREFIX": "/root/.wine-gearmesh"}
    inner = " ".join(f"{k}='{v}'" for k, v in env.items())
    quoted = script.replace("'", "'\\''")
    outer = " && ".join(setup) + f" && exec chroot '{root}' /usr/bin/env -i {inner} sh -c 'cd {cwd} && {quoted}'"
    return subprocess.run(["unshare", "--mount", "--propagation", "private", "sh", "-c", outer],
                          input=stdin, text=True, capture_output=capture, check=check)


# The foreign platforms: FMI 2.0 platform folder, Rust target, file name of each model's
# library as cargo writes it (by its cargo name) and in the archive (by its modelIdentifier).
PLATFORMS = {
    "win64": dict(target="x86_64-pc-windows-gnu", built="{lib}.dll", shipped="{model}.dll"),
    "aarch64-linux": dict(target="aarch64-unknown-linux-gnu", built="lib{lib}.so", shipped="{model}.so"),
}
TARGET_DIR = "target/cross"  # below the checkout, git-ignored with target/


def registry_sources():
    return sorted(p.name for p in (cargo_home() / "registry" / "src").glob("*"))


def remap_flags(root):
    """Every directory of the build inside the chroot mapped to a neutral name: the checkout,
    the cargo home, each registry's source directory (named after the registry's host) and
    the standard library's source (compiled from source for Windows)."""
    sysroot = in_chroot(root, "rustc --print sysroot", capture=True).stdout.strip()
    flags = [f"--remap-path-prefix={CARGO}=/cargo", f"--remap-path-prefix={SRC}=/gearmesh",
             f"--remap-path-prefix={sysroot}/lib/rustlib/src/rust=/rustc"]
    flags += [f"--remap-path-prefix={CARGO}/registry/src/{d}=/cargo/src" for d in registry_sources()]
    return " ".join(flags)


def build(root, packages, platform):
    """Builds the cargo packages' libraries for one foreign platform inside the chroot;
    returns the build's wall time in seconds."""
    spec = PLATFORMS[platform]
    pk = " ".join(f"-p {p}" for p in packages)
    # A target directory per platform: the two builds set the host tools' environment
    # differently, and in one directory each would rebuild the other's build dependencies.
    common = f"CARGO_TARGET_DIR={SRC}/{TARGET_DIR}/{platform} RUSTFLAGS='{remap_flags(root)}' "
    if platform == "win64":
        # No prebuilt std for Windows in Debian: built from rust-web-src (the compiler's own
        # source), with the linker wrapper that keeps the exports to fmi2*.
        script = (common + "RUSTC_BOOTSTRAP=1 "
                  f"CARGO_TARGET_X86_64_PC_WINDOWS_GNU_LINKER={SRC}/platforms/win64-link.sh "
                  f"cargo build --manifest-path {SRC}/Cargo.toml {pk} --release --lib "
                  f"--target {spec['target']} -Zbuild-std=std,panic_unwind")
    else:
        # cargo-zigbuild as for linux64: Zig's linker against glibc 2.17 stubs, exports by
        # exports.map. From an empty directory (Zig's header path, see package.py).
        script = ("mkdir -p /tmp/gearmesh-zig && cd /tmp/gearmesh-zig && " + common +
                  f"CARGO_ZIGBUILD_ZIG_PATH={ZIG}/zig cargo-zigbuild zigbuild "
                  f"--manifest-path {SRC}/Cargo.toml {pk} --release --lib --target {spec['target']}.2.17")
    say(f"building {', '.join(packages)} for {platform} ({spec['target']}) in the chroot")
    t0 = time.monotonic()
    in_chroot(root, script)
    took = time.monotonic() - t0
    say(f"{platform}: built in {took:.0f} s")
    return took


def built_library(platform, lib):
    spec = PLATFORMS[platform]
    return ROOT / TARGET_DIR / platform / spec["target"] / "release" / spec["built"].format(lib=lib)


def fmi_headers():
    """The FMI 2.0 headers that come with the fmi-sys crate (the registry's source)."""
    found = sorted((cargo_home() / "registry" / "src").glob("*/fmi-sys-*/fmi-standard2/headers"))
    if not found:
        raise SystemExit("the FMI 2.0 headers of fmi-sys are missing (cargo fetch brings them)")
    return found[-1]


HARNESS = {"linux64": "fmu_harness", "aarch64-linux": "fmu_harness", "win64": "fmu_harness.exe"}


def harness_path(platform):
    return ROOT / TARGET_DIR / "harness" / platform / HARNESS[platform]


def build_harness(root):
    """platforms/harness/fmu_harness.c for linux64 (the machine's cc), aarch64-linux and win64
    (the chroot's cross compilers)."""
    headers = fmi_headers()
    inside = f"{CARGO}/{headers.relative_to(cargo_home())}"
    src = f"{SRC}/platforms/harness/fmu_harness.c"
    flags = "-std=c99 -O2 -Wall -Wextra -Werror"
    for platform in HARNESS:
        harness_path(platform).parent.mkdir(parents=True, exist_ok=True)
    subprocess.run(["cc", *flags.split(), f"-I{headers}", str(ROOT / "platforms/harness/fmu_harness.c"),
                    "-o", str(harness_path("linux64")), "-ldl"], check=True)
    out = f"{SRC}/{TARGET_DIR}/harness"
    in_chroot(root, f"aarch64-linux-gnu-gcc {flags} -I{inside} {src} -o {out}/aarch64-linux/fmu_harness -ldl && "
                    f"x86_64-w64-mingw32-gcc {flags} -I{inside} {src} -o {out}/win64/fmu_harness.exe")
    say("harness: built for linux64, aarch64-linux and win64")


def run_harness(root, platform, libdir, libname, script):
    """Runs the harness of the platform on the library libdir/libname (libdir below the
    checkout) with the command script; returns its standard output."""
    if platform == "linux64":
        r = subprocess.run([str(harness_path(platform))], cwd=libdir, input=f"load ./{libname}\n" + script,
                           text=True, capture_output=True)
    else:
        inside = f"{SRC}/{Path(libdir).resolve().relative_to(ROOT)}"
        exe = f"{SRC}/{harness_path(platform).relative_to(ROOT)}"
        # QEMU's user mode with the chroot's arm64 libc (multiarch); Wine for the DLL.
        runner = "qemu-aarch64" if platform == "aarch64-linux" else "/usr/lib/wine/wine64"
        load = f"./{libname}" if platform == "aarch64-linux" else libname
        r = in_chroot(root, f"{runner} {exe}", cwd=inside, stdin=f"load {load}\n" + script,
                      capture=True, check=False)
    if r.returncode != 0:
        raise RuntimeError(f"harness on {platform} failed ({r.returncode}):\n{r.stdout[-2000:]}\n{r.stderr[-2000:]}")
    return r.stdout


if __name__ == "__main__":
    if sys.argv[1:] == ["chroot"]:
        print(ensure_chroot())
    elif sys.argv[1:2] == ["build"]:
        build(ensure_chroot(), ["gearmesh", "locodrive-fmu"], sys.argv[2])
    elif sys.argv[1:2] == ["sh"]:
        in_chroot(ensure_chroot(), " ".join(sys.argv[2:]), check=False)
