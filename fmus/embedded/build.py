"""Cross-build the module controller for a slave's microcontroller: the FMU's own model sources
(fmus/build.py model_files: model.c, the CasADi regressor, the shared code) with the freestanding
harness.c instead of the FMI layer, linked by link.ld without a heap, and its flash and RAM use.

    vdcsim embedded build [--target NAME] [--precision double|single]

The toolchains are Debian's (`make embedded-toolchains` installs them); a target whose compiler is
missing is reported as such, not built.
"""
from __future__ import annotations

import os
import shutil
import subprocess
import tempfile
from dataclasses import dataclass
from pathlib import Path

from elftools.elf.elffile import ELFFile

from fmus import variables
from fmus.build import DEFAULT_OUT, config_h, model_files, precision_h, token

HERE = Path(__file__).resolve().parent
# the same warnings as the FMU's; no fused multiply-add, so that every product rounds as on the host
CFLAGS = ["-std=c99", "-O2", "-ffp-contract=off", "-fno-math-errno", "-ffunction-sections", "-fdata-sections",
          "-Wall", "-Wextra", "-Werror", "-Wno-unused-parameter", "-DCASADI_SYMBOL_EXPORT="]
LDFLAGS = ["-nostartfiles", "-Wl,--gc-sections", f"-T{HERE / 'link.ld'}"]


@dataclass(frozen=True)
class Target:
    name: str
    description: str
    cc: str
    flags: tuple  # the core's: CPU, FPU, ABI
    libc: tuple  # the C library's specs (its libm, no system calls)
    packages: str  # the Debian packages of its toolchain
    precisions: tuple  # the builds it has a floating-point unit for
    arch: str  # the emulator's: arm | riscv32
    cpu: str  # unicorn's CPU model


TARGETS = {t.name: t for t in (
    Target("cortex-m7", "ARM Cortex-M7, FPv5 double-precision FPU (e.g. STM32H7 at 480 MHz)", "arm-none-eabi-gcc",
           ("-mcpu=cortex-m7", "-mfpu=fpv5-d16", "-mfloat-abi=hard", "-mthumb"), ("--specs=picolibc.specs",),
           "gcc-arm-none-eabi picolibc-arm-none-eabi", ("double", "single"), "arm", "CORTEX_M7"),
    Target("cortex-m4f", "ARM Cortex-M4F, FPv4 single-precision FPU (double in software)", "arm-none-eabi-gcc",
           ("-mcpu=cortex-m4", "-mfpu=fpv4-sp-d16", "-mfloat-abi=hard", "-mthumb"), ("--specs=picolibc.specs",),
           "gcc-arm-none-eabi picolibc-arm-none-eabi", ("single",), "arm", "CORTEX_M4"),
    Target("rv32imafdc", "32-bit RISC-V with the F and D extensions (RV32GC)", "riscv64-unknown-elf-gcc",
           ("-march=rv32imafdc", "-mabi=ilp32d", "-Wl,--no-relax"), ("--specs=picolibc.specs",),
           "gcc-riscv64-unknown-elf picolibc-riscv64-unknown-elf", ("double", "single"), "riscv32", "ANY"),
)}
OUT = DEFAULT_OUT.parent / "embedded"


class ToolchainMissing(RuntimeError):
    pass


@dataclass(frozen=True)
class Image:
    """A built controller: its ELF and what it takes of the part's memories (bytes)."""

    target: Target
    precision: str
    elf: Path
    flash: int  # code, constants and the initial values of .data
    ram: int  # .data and .bss (the stack comes on top: the emulator measures its peak)
    sections: dict


def available(target: Target) -> bool:
    return shutil.which(target.cc) is not None


def build(target: Target, precision: str = "double", out_dir: Path = OUT) -> Image:
    """Compile and link the module controller for target; raises ToolchainMissing without its compiler."""
    if precision not in target.precisions:
        raise ValueError(f"{target.name} has no FPU for the {precision}-precision build "
                         f"(it builds {', '.join(target.precisions)})")
    if not available(target):
        raise ToolchainMissing(f"{target.cc} not found: install Debian's {target.packages} "
                               "(make embedded-toolchains)")
    table = variables.module()
    out_dir.mkdir(parents=True, exist_ok=True)
    elf = out_dir / f"vdc_module-{target.name}-{precision}.elf"
    with tempfile.TemporaryDirectory() as tmp:
        src = Path(tmp)
        for f in model_files(table) + [HERE / "harness.c"]:
            shutil.copy(f, src / f.name)
        (src / "config.h").write_text(config_h(table, token(table, precision=precision)))
        (src / "precision.h").write_text(precision_h(precision))
        c_files = sorted(str(p) for p in src.glob("*.c"))
        partial = out_dir / f".{elf.name}.{os.getpid()}"  # then put in place at once: another process may read elf
        cmd = [target.cc, *target.flags, *target.libc, *CFLAGS, f"-I{src}", *LDFLAGS, "-o", str(partial), *c_files, "-lm"]
        res = subprocess.run(cmd, capture_output=True, text=True)
        if res.returncode != 0:
            partial.unlink(missing_ok=True)
            raise RuntimeError(f"cross-compiling for {target.name} failed:\n{res.stderr}")
        os.replace(partial, elf)
    return image(target, precision, elf)


def image(target: Target, precision: str, elf: Path) -> Image:
    with open(elf, "rb") as f:
        sections = {s.name: s["sh_size"] for s in ELFFile(f).iter_sections() if s["sh_flags"] & 0x2}  # SHF_ALLOC
    data = sections.get(".data", 0)
    flash = sum(v for k, v in sections.items() if k not in (".data", ".bss")) + data
    return Image(target, precision, elf, flash, data + sections.get(".bss", 0), sections)
