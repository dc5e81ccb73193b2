"""The foreign binaries of the multi-platform FMUs against the Linux x86-64 one.

The C harness (platforms/harness) runs the same call sequence on each binary of
dist/GearMesh.fmu and dist/LocoDrive.fmu: natively for linux64, under QEMU's user mode for
aarch64-linux and under Wine for win64, both inside the chroot of platforms/cross.py. Each
sequence covers a run-up slice (ramped input), a steady state with flank separation (GearMesh),
an FMU state got, serialized, deserialized and restored (the steps after it repeat exactly), and
a refused bad parameter with its message. aarch64 must agree with x86-64 bit for bit; Windows
(another libm) within 1e-9 relative to each variable's scale, with the same statuses, messages
(numbers in them within the same tolerance) and step statistics.

Needs the FMUs made by `python3 package.py --platforms all` (skipped otherwise, unless
GEARMESH_PLATFORMS_REQUIRED=1, as in CI, which makes a missing platform a failure).
"""

import os
import re
import struct
import subprocess
import sys
import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "platforms"))
import cross  # noqa: E402

REQUIRED = os.environ.get("GEARMESH_PLATFORMS_REQUIRED") == "1"
FOREIGN = ["aarch64-linux", "win64"]
# Relative tolerance by platform and section of the call sequence. Windows has another libm
# (msvcrt's: its last bits differ from glibc's in places); in the steady state with contact
# losses every impact amplifies such a difference (about e-fold per 5 ms, measured), so that
# section, 20 ms long, has the bound its measurement allows (docs/PLATFORMS.md).
REL_TOL = {"aarch64-linux": {"": 0.0}, "win64": {"": 1e-9, "separation": 1e-6}}
EXT = {"linux64": ".so", "aarch64-linux": ".so", "win64": ".dll"}


def bits(x):
    return format(struct.unpack("<Q", struct.pack("<d", float(x)))[0], "016x")


def unbits(h):
    return struct.unpack("<d", struct.pack("<Q", int(h, 16)))[0]


class Model:
    """The packaged model description of an FMU: GUID, value references, log categories."""

    def __init__(self, fmu):
        with zipfile.ZipFile(fmu) as z:
            self.names = z.namelist()
            root = ET.fromstring(z.read("modelDescription.xml"))
        self.fmu = fmu
        self.guid = root.get("guid")
        self.id = root.find("CoSimulation").get("modelIdentifier")
        self.vr = {sv.get("name"): int(sv.get("valueReference")) for sv in root.iter("ScalarVariable")}
        self.kind = {sv.get("name"): list(sv)[0].tag for sv in root.iter("ScalarVariable")}
        self.outputs = [sv.get("name") for sv in root.iter("ScalarVariable")
                        if sv.get("causality") == "output" and list(sv)[0].tag == "Real"]
        self.categories = [c.get("name") for c in root.iter("Category")]

    def vrs(self, names):
        return " ".join(str(self.vr[n]) for n in names)

    def set_real(self, **values):
        return "set_real " + " ".join(f"{self.vr[k]} {bits(v)}" for k, v in values.items()) + "\n"

    def start(self):
        return (f"instantiate {self.id} {self.guid} file:///resources\n"
                f"logging {' '.join(self.categories)}\nsetup {bits(0.0)}\n")

    def extract(self, platform):
        """The platform's binary from the archive, into target/cross/run/<model>/<platform>/."""
        name = f"binaries/{platform}/{self.id}{EXT[platform]}"
        if name not in self.names:
            return None
        out = ROOT / cross.TARGET_DIR / "run" / self.id / platform
        out.mkdir(parents=True, exist_ok=True)
        with zipfile.ZipFile(self.fmu) as z:
            (out / f"{self.id}{EXT[platform]}").write_bytes(z.read(name))
        return out


def steps(model, n, t0, h, names):
    return f"steps {n} {bits(t0)} {bits(h)} {model.vrs(names)}\n"


def state_round_trip(model, t0, h, n, names):
    """FMU state got and serialized; n steps; deserialized, restored; the same n steps again."""
    return ("get_state\nserialize\n" + steps(model, n, t0, h, names) + "deserialize\nset_state\n"
            + steps(model, n, t0, h, names) + "free_state\n")


def steady_setup(m):
    F, r_b1, r_b2 = 50e3 * 0.150, 0.29882, 0.36648
    return (m.set_real(w1_start=1000 * 3.141592653589793 / 30, T1=F * r_b1, T2=F * r_b2)
            + "enter_init\nexit_init\n")


_steady = {}


def steady_state(m):
    """The serialized FMU state of the steady state with separation after 0.2 s, made by the
    linux64 binary: the chaotic contact losses amplify the last bit of a libm difference by
    about e per 5 ms, so each platform starts from these same bytes and runs 40 ms from there
    (the restore of a state serialized on another platform is tested on the way)."""
    if m.id not in _steady:
        script = (m.start() + steady_setup(m) + steps(m, 200, 0.0, 1e-3, [])
                  + "get_state\nserialize\nstate_hex\nfree\n")
        out = cross.run_harness(None, "linux64", m.extract("linux64"), m.id + ".so", script)
        _steady[m.id] = next(x.split()[1] for x in out.splitlines() if x.startswith("state "))
    return _steady[m.id]


def gearmesh_script(m):
    out = m.outputs
    r_b1, r_b2 = 0.29882, 0.36648
    F = 500e3 * 0.150
    # The run-up slice: 600 rpm, T1 above the load torque, ramped over the first step.
    s = "mark run-up\n" + m.start() + m.set_real(w1_start=600 * 3.141592653589793 / 30, T1=1.1 * F * r_b1, T2=F * r_b2)
    s += "enter_init\nexit_init\n"
    s += f"set_real_der {m.vr['T1']} 1 {bits(2e4)}\nstep {bits(0.0)} {bits(1e-3)}\n"
    s += steps(m, 99, 1e-3, 1e-3, out)
    s += f"get_int {m.vrs(['n_contact', 'tooth_1'])}\nget_bool {m.vr['separated']}\n"
    s += f"get_real {m.vrs(['eps_alpha', 'c_gamma', 'omega_s', 'n_E1'])}\n"
    s += state_round_trip(m, 0.1, 1e-3, 20, out)
    s += "terminate\nfree\n"
    # The steady state with flank separation: 50 N/mm near the main resonance, from the state
    # that the linux64 binary reached after 0.2 s (serialized there, restored here).
    s += "mark separation\n" + m.start() + steady_setup(m)
    s += f"load_hex {steady_state(m)}\ndeserialize\nset_state\n"
    s += steps(m, 20, 0.2, 1e-3, out) + f"get_bool {m.vr['separated']}\nfree_state\nterminate\nfree\n"
    s += "mark refusal\n" + m.start() + m.set_real(b=-0.1) + f"set_int {m.vr['z1']} 3\n"
    s += m.set_real(tol=1.0)
    s += "enter_init\n" + m.set_real(C_a1=0.05) + "exit_init\nfree\n"
    return s


def locodrive_script(m):
    out = m.outputs
    ports = ["phi1", "w1", "phi2", "w2"]
    w1, ratio, h = 100.0, 53 / 65, 2.5e-4
    # The run-up slice: the gear ports turning at 100 rad/s, moved on every step.
    s = "mark run-up\n" + m.start() + m.set_real(phi1=0.0, w1=w1, phi2=0.0, w2=w1 * ratio)
    s += "enter_init\nexit_init\n"
    for k in range(100):
        t = k * h
        s += m.set_real(phi1=w1 * t, w1=w1, phi2=w1 * ratio * t, w2=w1 * ratio)
        s += f"step {bits(t)} {bits(h)}\nget_real {m.vrs(out)}\n"
    s += state_round_trip(m, 100 * h, h, 20, out)
    s += "terminate\nfree\n"
    s += "mark refusal\n" + m.start() + m.set_real(k_ms=-1.0) + f"set_int {m.vr['control']} 7\n"
    s += m.set_real(**{ports[1]: 1e6}) + "enter_init\nexit_init\nfree\n"
    return s


SCRIPTS = {"GearMesh": gearmesh_script, "LocoDrive": locodrive_script}


def parse(text):
    """The harness's output as a list of (kind, fields); reals as {vr: value}."""
    lines = []
    for line in text.splitlines():
        kind, _, rest = line.partition(" ")
        if kind == "real":
            status, *values = rest.split()
            lines.append((kind, status, [(int(v.split(":")[0]), unbits(v.split(":")[1])) for v in values]))
        else:
            lines.append((kind, rest, None))
    return lines


NUMBER = re.compile(r"[-+]?(?:\d+\.\d*|\.\d+|\d+)(?:[eE][-+]?\d+)?")


def same_message(a, b, rel):
    """Log messages: the same words, numbers within rel (integers, such as step counts, exact)."""
    if NUMBER.sub("#", a) != NUMBER.sub("#", b):
        return False
    for x, y in zip(NUMBER.findall(a), NUMBER.findall(b)):
        if re.fullmatch(r"[-+]?\d+", x) or rel == 0.0:
            if x != y:
                return False
        elif abs(float(x) - float(y)) > rel * max(abs(float(x)), abs(float(y))) + 1e-300:
            return False
    return True


def compare(ref, got, tolerances):
    """{section: (worst relative difference, number of values)}; asserts the structure, the
    statuses and the values within the section's tolerance."""
    assert len(ref) == len(got), f"{len(got)} result lines, {len(ref)} on linux64"
    scale = {}
    for _kind, _, values in ref:
        for vr, v in values or []:
            scale[vr] = max(scale.get(vr, 0.0), abs(v))
    figures, section = {}, ""
    for i, ((k1, r1, v1), (k2, r2, v2)) in enumerate(zip(ref, got)):
        assert k1 == k2, f"line {i}: {k2} where linux64 has {k1}"
        if k1 == "mark":
            assert r1 == r2
            section = r1
        rel = tolerances.get(section, tolerances[""])
        worst, count = figures.get(section, (0.0, 0))
        if k1 == "log":
            assert same_message(r1, r2, rel), f"line {i}: log\n  linux64: {r1}\n  here:    {r2}"
            continue
        if k1 == "serialize" and rel > 0.0:
            # The state's bytes hold the doubles: only their count must agree off bit-exactness.
            r1, r2 = r1.rsplit(" ", 1)[0], r2.rsplit(" ", 1)[0]
        assert r1 == r2, f"line {i}: {k1} {r2} where linux64 has {k1} {r1}"
        for (vr, a), (vr2, b) in zip(v1 or [], v2 or []):
            assert vr == vr2
            count += 1
            if a == b or (a != a and b != b):
                continue
            d = abs(a - b) / max(abs(a), abs(b), scale[vr], 1e-300)
            worst = max(worst, d)
            assert d <= rel, (f"line {i} ({section}): value reference {vr}: {b!r} where linux64 has "
                              f"{a!r} ({d:.2e} relative)")
        figures[section] = (worst, count)
    return figures


_linux = {}


def linux_run(model):
    if model.id not in _linux:
        libdir = model.extract("linux64")
        _linux[model.id] = cross.run_harness(None, "linux64", libdir, model.id + ".so", SCRIPTS[model.id](model))
    return _linux[model.id]


@pytest.fixture(scope="module")
def chroot():
    root = cross.chroot_dir()
    if not (root / ".gearmesh-complete").exists():
        if REQUIRED:
            pytest.fail(f"no chroot at {root} (package.py --platforms makes it)")
        pytest.skip("no chroot (package.py --platforms makes it)")
    if not all(cross.harness_path(p).exists() for p in cross.HARNESS):
        cross.build_harness(root)
    return root


def model_of(name):
    fmu = ROOT / "dist" / f"{name}.fmu"
    if not fmu.exists():
        pytest.skip(f"no dist/{name}.fmu")
    return Model(fmu)


def foreign_libdir(name, platform):
    """The model of dist/<name>.fmu and its <platform> binaries extracted (a failure where the
    platforms are required, else a skip, when the archive has none)."""
    model = model_of(name)
    libdir = model.extract(platform)
    if libdir is None:
        if REQUIRED:
            pytest.fail(f"dist/{name}.fmu has no binaries/{platform}")
        pytest.skip(f"dist/{name}.fmu has no binaries/{platform} (package.py --platforms all)")
    return model, libdir


@pytest.mark.parametrize("platform", FOREIGN)
@pytest.mark.parametrize("name", ["GearMesh", "LocoDrive"])
def test_foreign_binary_agrees_with_linux(chroot, name, platform):
    model, libdir = foreign_libdir(name, platform)
    ref = parse(linux_run(model))
    got = parse(cross.run_harness(chroot, platform, libdir, model.id + EXT[platform], SCRIPTS[name](model)))
    assert ref[-1][0] == "end" and got[-1][0] == "end"
    for section, (worst, count) in compare(ref, got, REL_TOL[platform]).items():
        print(f"{name} {platform} {section or 'start'}: {count} values, largest relative difference {worst:.2e}")


@pytest.mark.parametrize("name", ["GearMesh", "LocoDrive"])
def test_linux_sequence_covers_what_it_claims(name):
    """The call sequence on linux64 itself: the steps after a restored state repeat the steps
    after the state was got, a bad parameter is refused with a message, and (GearMesh) the
    steady state separates the flanks."""
    model = model_of(name)
    out = linux_run(model)
    lines = parse(out)
    assert lines[-1][0] == "end"
    text = out.splitlines()
    start = text.index("serialize 0 " + text[text.index("get_state 0") + 1].split(" ", 2)[2])
    mid = text.index("set_state 0", start)
    first = [x for x in text[start + 1:mid] if x.startswith(("real", "step"))]
    again = [x for x in text[mid + 1:] if x.startswith(("real", "step"))][:len(first)]
    assert first and first == again
    assert any(x.startswith("log 3 ") for x in text), "no refusal (fmi2Error) logged"
    assert any(re.match(r"set_(real|int) 3", x) for x in text)
    if name == "GearMesh":
        F = [v for k, _, vals in lines if k == "real" for vr, v in vals if vr == model.vr["F_mesh"]]
        assert min(F) == 0.0, "the steady state never separated the flanks"


# What each foreign binary shows to its host: exactly the FMI functions, no build path, and
# the oldest system it needs (docs/PLATFORMS.md).
sys.path.insert(0, str(ROOT / "tests" / "python"))
from test_platform import FMI2_COMMON, FMI2_CS, FMI2_ME  # noqa: E402

# The DLLs of every Windows 10 and later (bcryptprimitives.dll: ProcessPrng, Windows 10+).
WINDOWS_DLLS = {"kernel32.dll", "ntdll.dll", "msvcrt.dll", "bcryptprimitives.dll", "userenv.dll",
                "ws2_32.dll", "advapi32.dll", "api-ms-win-core-synch-l1-2-0.dll"}


def tool(*args):
    return subprocess.run(list(args), check=True, capture_output=True, text=True).stdout


def foreign_binary(name, platform):
    model, libdir = foreign_libdir(name, platform)
    return libdir / f"{model.id}{EXT[platform]}"


def exports_and_needs(path, platform):
    """(exported function names, needed libraries, the newest GLIBC version or None)."""
    if platform == "win64":
        out = tool("objdump", "-p", str(path))
        table = out.split("[Ordinal/Name Pointer] Table", 1)[1].split("\n\n", 1)[0]
        exported = set(re.findall(r"\]\s+(\S+)\s*$", table, re.M))
        needed = {d.lower() for d in re.findall(r"DLL Name: (\S+)", out)}
        return exported, needed, None
    syms = tool("readelf", "--wide", "--dyn-syms", str(path))
    exported = {f[7].split("@")[0] for f in (line.split() for line in syms.splitlines())
                if len(f) >= 8 and f[6] != "UND" and f[3] in ("FUNC", "OBJECT") and f[4] == "GLOBAL"}
    needed = set(re.findall(r"\(NEEDED\)\s+Shared library: \[([^\]]+)\]", tool("readelf", "-d", str(path))))
    versions = re.findall(r"GLIBC_([0-9]+(?:\.[0-9]+)+)", tool("readelf", "--wide", "-V", str(path)))
    return exported, needed, max(tuple(int(x) for x in v.split(".")) for v in versions)


@pytest.mark.parametrize("platform", FOREIGN)
@pytest.mark.parametrize("name", ["GearMesh", "LocoDrive"])
def test_foreign_binary_exports_needs_and_paths(name, platform):
    path = foreign_binary(name, platform)
    exported, needed, glibc = exports_and_needs(path, platform)
    assert exported - set(FMI2_COMMON + FMI2_ME + FMI2_CS) == set(), "exports beyond the FMI functions"
    assert set(FMI2_COMMON + FMI2_CS) - exported == set(), "FMI Co-Simulation functions missing"
    if platform == "win64":
        assert needed <= WINDOWS_DLLS, f"DLLs beyond Windows 10's own: {sorted(needed - WINDOWS_DLLS)}"
    else:
        assert glibc <= (2, 17), f"needs GLIBC {glibc}"
        assert needed <= {"libc.so.6", "libm.so.6", "libdl.so.2", "libpthread.so.0", "librt.so.1",
                          "libgcc_s.so.1", "ld-linux-aarch64.so.1"}, needed
    data = path.read_bytes()
    for build_path in [ROOT, ROOT.parent, cross.cargo_home(), Path.home(), cross.cache_dir()]:
        assert str(build_path).encode() + b"/" not in data, f"the binary embeds {build_path}"
    for inside in [cross.SRC, cross.CARGO + "/registry", "/usr/lib/rustlib", "/tmp"]:
        # (a path of its own, not the tail of a remapped one such as /cargo/src/...)
        assert not re.search(rb"(?<![\w.-])" + re.escape(inside.encode()) + b"/", data), \
            f"the binary embeds the chroot's {inside}"
    assert not re.search(rb"index\.[A-Za-z0-9.-]+-[0-9a-f]{16}", data), "a registry's directory"
