"""Compile the generated C code and run it: host gcc, arm-none-eabi-gcc for the Cortex-M4F, QEMU.

Used by the tests (``tests/codegen/test_codegen_*.py``) and by ``codegen/bench.py``; it needs a
checkout (the drivers and the QEMU startup files live in the repository's ``codegen/``).
The compiler flags here are the same as in ``codegen/Makefile``.
"""
from __future__ import annotations

import os
import shutil
import struct
import subprocess
from dataclasses import dataclass
from pathlib import Path

from .sources import package_root

__all__ = ["CODEGEN_DIR", "HOST_CFLAGS", "M4F_ARCH", "M4F_CFLAGS", "SANITIZE", "missing_m4f_tools",
           "compile_host", "compile_m4f", "compile_m4f_objects", "run_qemu", "qemu_command", "Driver",
           "to_hex", "from_hex", "DEBIAN_PACKAGES", "check_single_precision", "run_batch", "CRAZYFLIE_CFLAGS",
           "write_crazyflie_stubs", "compile_crazyflie_objects", "compile_crazyflie_qemu", "compile_crazyflie_host"]

CODEGEN_DIR = package_root() / "codegen"
HOST_CC = os.environ.get("FXT_HOST_CC", "gcc")
M4F_CC = "arm-none-eabi-gcc"
QEMU = "qemu-system-arm"
WARN = ["-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic", "-Wvla"]
HOST_CFLAGS = WARN + ["-O2"]
M4F_ARCH = ["-mcpu=cortex-m4", "-mthumb", "-mfpu=fpv4-sp-d16", "-mfloat-abi=hard"]
M4F_CFLAGS = M4F_ARCH + WARN + ["-Wdouble-promotion", "-Wfloat-conversion", "-O2", "-fno-math-errno",
                                "-ffunction-sections", "-fdata-sections"]
SANITIZE = ["-fsanitize=address,undefined", "-fno-sanitize-recover=all", "-fno-omit-frame-pointer", "-g"]
LIB_SOURCES = ("fxt.c", "fxt_kernels.c")

#: the flags the Crazyflie firmware compiles an out-of-tree app with for the CF2 (STM32F405), release build:
#: bitcraze/crazyflie-firmware Makefile (ARCH_CFLAGS; -Os -Werror without CONFIG_DEBUG) and
#: tools/kbuild/Makefile.kbuild (KBUILD_CFLAGS, KBUILD_CPPFLAGS, -include autoconf.h of firmwareINCLUDE)
CRAZYFLIE_CFLAGS = ["-mcpu=cortex-m4", "-mthumb", "-mfloat-abi=hard", "-mfpu=fpv4-sp-d16", "-g3", "-fno-math-errno",
                    "-DARM_MATH_CM4", "-D__FPU_PRESENT=1", "-mfp16-format=ieee", "-Wno-array-bounds",
                    "-Wno-stringop-overread", "-Wno-stringop-overflow", "-DSTM32F4XX", "-DSTM32F40_41xxx",
                    "-DHSE_VALUE=8000000", "-DUSE_STDPERIPH_DRIVER", "-Os", "-Werror", "-Wall", "-Wmissing-braces",
                    "-fno-strict-aliasing", "-ffunction-sections", "-fdata-sections", "-Wdouble-promotion",
                    "-std=gnu11", "-DCRAZYFLIE_FW", "-D__firmware__", "-fno-exceptions", "-include", "autoconf.h"]
#: the app's C sources, in its src/ folder
CRAZYFLIE_SOURCES = ("fxt_crazyflie.c", "fxt.c", "fxt_kernels.c")

#: tool -> the Debian package that provides it
DEBIAN_PACKAGES = {M4F_CC: "gcc-arm-none-eabi", "newlib (rdimon.specs)": "libnewlib-arm-none-eabi",
                   QEMU: "qemu-system-arm"}


def _run(cmd, **kw):
    res = subprocess.run(cmd, capture_output=True, text=True, **kw)
    if res.returncode != 0:
        raise RuntimeError(f"command failed ({res.returncode}): {' '.join(map(str, cmd))}\n{res.stdout}{res.stderr}")
    return res


def missing_m4f_tools(need_qemu: bool = True) -> list[str]:
    """Debian packages missing for the Cortex-M4F build (and QEMU runs), [] if all present."""
    missing = []
    if shutil.which(M4F_CC) is None:
        missing.append(DEBIAN_PACKAGES[M4F_CC])
    else:
        res = subprocess.run([M4F_CC, *M4F_ARCH, "--specs=rdimon.specs", "-print-file-name=librdimon.a"],
                             capture_output=True, text=True)
        if res.returncode != 0 or not Path(res.stdout.strip()).is_absolute():
            missing.append(DEBIAN_PACKAGES["newlib (rdimon.specs)"])
    if need_qemu and shutil.which(QEMU) is None:
        missing.append(DEBIAN_PACKAGES[QEMU])
    return missing


def compile_host(gen: Path, precision: str, out: Path, *, sanitize: bool = False, extra=(),
                 main: Path | None = None) -> Path:
    """Build an executable from the generated library of ``precision`` plus ``main`` (default: the driver)."""
    src = Path(gen) / precision
    main = Path(main) if main else CODEGEN_DIR / "drivers" / "fxt_driver.c"
    flags = HOST_CFLAGS + (SANITIZE if sanitize else []) + list(extra)
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    _run([HOST_CC, *flags, f"-I{src}", *(str(src / s) for s in LIB_SOURCES), str(main), "-lm", "-o", str(out)])
    return out


def compile_m4f_objects(gen: Path, outdir: Path, *, stack_usage: bool = True, extra=()) -> list[Path]:
    """Compile the float library for the Cortex-M4F; returns the object files (and .su files next to them).
    ``extra`` flags come after :data:`M4F_CFLAGS` (e.g. ``-Os`` in place of its ``-O2``)."""
    src = Path(gen) / "float"
    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    objs = []
    for s in LIB_SOURCES:
        obj = outdir / (Path(s).stem + ".o")
        _run([M4F_CC, *M4F_CFLAGS, *extra, *(["-fstack-usage"] if stack_usage else []), f"-I{src}", "-c", str(src / s),
              "-o", str(obj)])
        objs.append(obj)
    return objs


def check_single_precision(objects) -> list[str]:
    """External symbols of the float objects; raise if any is a double helper or double libm.

    Allowed: fxt_* (between the objects), memset/memcpy and single-precision libm (``*f``);
    the disassembly must not mention __aeabi double helpers or .f64 instructions.
    """
    import re
    allowed = re.compile(r"(fxt_\w+|memset|memcpy|(" + "|".join(SP_LIBM) + r")f)\Z")
    undef = set()
    for obj in objects:
        out = _run([M4F_CC.replace("gcc", "nm"), "-u", str(obj)]).stdout
        undef.update(line.split()[-1] for line in out.splitlines() if line.strip())
    bad = sorted(u for u in undef if not allowed.match(u))
    if bad:
        raise RuntimeError(f"float library references {bad}: not single-precision")
    for obj in objects:
        dis = _run([M4F_CC.replace("gcc", "objdump"), "-d", str(obj)]).stdout
        hit = re.search(r"__aeabi_(d[a-z]|f2d|d2f|[iu]2d|l2d|ul2d)|\.f64", dis)
        if hit:
            raise RuntimeError(f"double-precision code in {obj}: {hit.group(0)}")
    return sorted(undef)


SP_LIBM = ("acos", "asin", "atan", "atan2", "cos", "sin", "tan", "cosh", "sinh", "tanh", "acosh", "asinh",
           "atanh", "exp", "exp2", "expm1", "log", "log10", "log1p", "log2", "pow", "sqrt", "cbrt", "fabs",
           "fmin", "fmax", "fmod", "floor", "ceil", "round", "trunc", "hypot", "copysign", "erf", "erfc")


def compile_m4f(gen: Path, out: Path, *, main: Path | None = None, extra=()) -> Path:
    """Link an ELF for QEMU mps2-an386: startup + float library + ``main`` (default: the driver)."""
    src = Path(gen) / "float"
    q = CODEGEN_DIR / "qemu"
    main = Path(main) if main else CODEGEN_DIR / "drivers" / "fxt_driver.c"
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    _run([M4F_CC, *M4F_CFLAGS, *extra, f"-I{src}", "--specs=rdimon.specs", "-T", str(q / "mps2_an386.ld"),
          "-Wl,--gc-sections", str(q / "startup.c"), *(str(src / s) for s in LIB_SOURCES), str(main), "-lm",
          "-o", str(out)])
    return out


def _qemu_major() -> int:
    try:
        out = subprocess.run([QEMU, "--version"], capture_output=True, text=True).stdout
        return int(out.split("version", 1)[1].split(".")[0])
    except (OSError, ValueError, IndexError):
        return 0


def qemu_command(elf: Path, args=(), *, log: Path | None = None) -> list[str]:
    """The QEMU command line; with ``log`` every executed instruction is logged there.

    One instruction per translation block (``-singlestep`` before QEMU 8, ``-accel
    tcg,one-insn-per-tb=on`` since) and ``-d exec,nochain``: one log line per executed
    instruction, ending with the name of the function it belongs to.
    """
    sh = ",".join(["enable=on", "target=native", f"arg={Path(elf).name}", *(f"arg={a}" for a in args)])
    cmd = [QEMU, "-M", "mps2-an386", "-nographic", "-monitor", "none", "-serial", "none",
           "-semihosting-config", sh, "-kernel", str(elf)]
    if log is not None:
        one = ["-accel", "tcg,one-insn-per-tb=on"] if _qemu_major() >= 8 else ["-singlestep"]
        cmd += [*one, "-d", "exec,nochain", "-D", str(log)]
    return cmd


def run_qemu(elf: Path, args=(), *, timeout: float = 600, log: Path | None = None) -> str:
    """Run ``elf`` on QEMU mps2-an386 with semihosting; return its stdout (raise on nonzero exit)."""
    res = subprocess.run(qemu_command(elf, args, log=log), capture_output=True, text=True, timeout=timeout,
                         stdin=subprocess.DEVNULL)
    if res.returncode != 0:
        raise RuntimeError(f"QEMU run of {elf} failed ({res.returncode}):\n{res.stdout[-2000:]}{res.stderr[-2000:]}")
    return res.stdout


# ----------------------------------------------------------------------------- record protocol

def to_hex(x: float, precision: str) -> str:
    if precision == "float":
        return struct.pack(">f", x).hex()
    return struct.pack(">d", x).hex()


def from_hex(h: str, precision: str) -> float:
    if precision == "float":
        return struct.unpack(">f", bytes.fromhex(h))[0]
    return struct.unpack(">d", bytes.fromhex(h))[0]


def encode(op: int, values, precision: str) -> str:
    return " ".join([format(op, "x"), *(to_hex(float(v), precision) for v in values)])


def decode(line: str, precision: str) -> tuple[int, list[float]]:
    parts = line.split()
    return int(parts[0]), [from_hex(p, precision) for p in parts[1:]]


@dataclass
class Driver:
    """A running host driver process (codegen/drivers/fxt_driver.c), one record per call."""

    exe: Path
    precision: str

    def __post_init__(self):
        env = dict(os.environ, ASAN_OPTIONS="detect_leaks=0:abort_on_error=1",
                   UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1")
        self.proc = subprocess.Popen([str(self.exe), "-"], stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                                     stderr=subprocess.PIPE, text=True, env=env)

    def call(self, op: int, values=()) -> tuple[int, list[float]]:
        self.proc.stdin.write(encode(op, values, self.precision) + "\n")
        self.proc.stdin.flush()
        line = self.proc.stdout.readline()
        if not line:
            err = self.proc.stderr.read()
            raise RuntimeError(f"driver {self.exe} died (exit {self.proc.wait()}):\n{err[-4000:]}")
        return decode(line, self.precision)

    def close(self):
        if self.proc.poll() is None:
            self.proc.stdin.close()
            self.proc.wait(timeout=30)
        err = self.proc.stderr.read()
        self.proc.stderr.close()
        self.proc.stdout.close()
        if self.proc.returncode != 0:
            raise RuntimeError(f"driver {self.exe} exited with {self.proc.returncode}:\n{err[-4000:]}")

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def run_batch(exe_or_runner, records, precision: str, workdir: Path) -> list[tuple[int, list[float]]]:
    """Write ``records`` [(op, values)] to a file, run the program on it, decode the output lines.

    ``exe_or_runner`` is a host executable path, or a callable (input file) -> stdout text
    (e.g. ``lambda f: run_qemu(elf, [f])``).
    """
    workdir = Path(workdir)
    workdir.mkdir(parents=True, exist_ok=True)
    fin = workdir / "records.txt"
    fin.write_text("".join(encode(op, v, precision) + "\n" for op, v in records))
    if callable(exe_or_runner):
        text = exe_or_runner(fin)
    else:
        text = _run([str(exe_or_runner), str(fin)]).stdout
    lines = [ln for ln in text.splitlines() if ln.strip()]
    if len(lines) != len(records):
        raise RuntimeError(f"expected {len(records)} result lines, got {len(lines)}:\n{text[-2000:]}")
    return [decode(ln, precision) for ln in lines]


# ----------------------------------------------------------------------------- Crazyflie app

def write_crazyflie_stubs(folder: Path) -> Path:
    """Write fxtsym's minimal firmware headers (:func:`fxtsym.codegen.crazyflie.stub_headers`) into ``folder``."""
    from .crazyflie import stub_headers
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    for name, text in stub_headers().items():
        (folder / name).write_text(text)
    return folder


def compile_crazyflie_objects(app: Path, stubs: Path, outdir: Path, extra=()) -> list[Path]:
    """Compile the app's sources (``app``/src) with the firmware's flags against the headers in ``stubs``."""
    src = Path(app) / "src"
    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    objs = []
    for s in CRAZYFLIE_SOURCES:
        obj = outdir / (Path(s).stem + ".o")
        _run([M4F_CC, *CRAZYFLIE_CFLAGS, *extra, f"-I{stubs}", f"-I{src}", "-c", str(src / s), "-o", str(obj)])
        objs.append(obj)
    return objs


def compile_crazyflie_qemu(app: Path, stubs: Path, out: Path, extra=()) -> Path:
    """Link the app with the firmware stand-in driver (codegen/drivers/fxt_cf_driver.c) for QEMU mps2-an386,
    every source with the firmware's flags."""
    src = Path(app) / "src"
    q = CODEGEN_DIR / "qemu"
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    _run([M4F_CC, *CRAZYFLIE_CFLAGS, *extra, f"-I{stubs}", f"-I{src}", "--specs=rdimon.specs", "-T",
          str(q / "mps2_an386.ld"), str(q / "startup.c"), *(str(src / s) for s in CRAZYFLIE_SOURCES),
          str(CODEGEN_DIR / "drivers" / "fxt_cf_driver.c"), "-lm", "-o", str(out)])
    return out


def compile_crazyflie_host(app: Path, stubs: Path, out: Path, *, sanitize: bool = True) -> Path:
    """The app with the firmware stand-in driver for the host (gnu11, -Wall -Werror -Wdouble-promotion,
    with AddressSanitizer and UndefinedBehaviorSanitizer by default).  The driver walks the PARAM/LOG
    sections entry by entry, so ASan must not pad the globals (``asan-globals=0``)."""
    src = Path(app) / "src"
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    flags = ["-std=gnu11", "-Wall", "-Wextra", "-Werror", "-Wdouble-promotion", "-O1", "-include", "autoconf.h"]
    san = [*SANITIZE, "--param", "asan-globals=0"] if sanitize else []
    _run([HOST_CC, *flags, *san, f"-I{stubs}", f"-I{src}",
          *(str(src / s) for s in CRAZYFLIE_SOURCES), str(CODEGEN_DIR / "drivers" / "fxt_cf_driver.c"), "-lm",
          "-o", str(out)])
    return out
