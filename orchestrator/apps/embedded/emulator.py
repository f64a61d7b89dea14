"""The cross-built module controller on an emulated core (the unicorn engine): its ELF loaded as a
part's startup code would leave it, its harness functions called by the target's calling
convention, every executed instruction counted, the stack's peak measured.

The controller runs as it would on the part, with its own C library (picolibc's libm); the values
go in and out through vdc_module at the offsets the firmware itself reports (vdc_variable).
"""
from __future__ import annotations

import struct

import numpy as np
import unicorn
from elftools.elf.elffile import ELFFile
from unicorn import arm_const as arm
from unicorn import riscv_const as rv

from fmus.embedded.build import Image

FLASH, FLASH_SIZE = 0x0000_0000, 2 << 20
RAM, RAM_SIZE = 0x2000_0000, 512 << 10
RETURN = FLASH + FLASH_SIZE - 0x100  # where a called function returns to: the emulation stops there
STACK_PAINT = 0xA5


def _thumb_lengths(code: bytes) -> int:
    """Instructions in a block of Thumb-2 code: a halfword whose top five bits are 11101, 11110 or
    11111 starts a 32-bit instruction (ARMv7-M Architecture Reference Manual, A5.1)."""
    n, i = 0, 0
    while i + 1 < len(code):
        hw = code[i] | code[i + 1] << 8
        i += 4 if hw >> 11 in (0b11101, 0b11110, 0b11111) else 2
        n += 1
    return n


def _riscv_lengths(code: bytes) -> int:
    """Instructions in a block of RISC-V code: low bits 11 mark a 32-bit one, else 16-bit (C)."""
    n, i = 0, 0
    while i < len(code):
        i += 4 if code[i] & 0b11 == 0b11 else 2
        n += 1
    return n


class EmulationError(RuntimeError):
    """The emulated part stopped inside a call: a fault (an undefined instruction, a bad address)."""


class Core:
    """One emulated part running one controller image."""

    def __init__(self, image: Image):
        t = image.target
        self.image, self.arm = image, t.arch == "arm"
        if self.arm:  # Thumb state; the CPU model makes it an M-profile core with its FPU
            self.uc = unicorn.Uc(unicorn.UC_ARCH_ARM, unicorn.UC_MODE_THUMB)
            self.uc.ctl_set_cpu_model(getattr(arm, f"UC_CPU_ARM_{t.cpu}"))
        else:
            self.uc = unicorn.Uc(unicorn.UC_ARCH_RISCV, unicorn.UC_MODE_RISCV32)
            self.uc.ctl_set_cpu_model(getattr(rv, f"UC_CPU_RISCV32_{t.cpu}"))
        uc = self.uc
        uc.mem_map(FLASH, FLASH_SIZE)
        uc.mem_map(RAM, RAM_SIZE)
        with open(image.elf, "rb") as f:
            elf = ELFFile(f)
            for seg in elf.iter_segments():  # .data at its RAM address, as the startup's copy leaves it
                if seg["p_type"] == "PT_LOAD" and seg["p_filesz"]:
                    uc.mem_write(seg["p_vaddr"], seg.data())
            self.symbols = {s.name: s["st_value"] for s in elf.get_section_by_name(".symtab").iter_symbols()
                            if s.name}
        if not self.arm:
            uc.reg_write(rv.UC_RISCV_REG_MSTATUS, uc.reg_read(rv.UC_RISCV_REG_MSTATUS) | 0x6000)  # FS: FPU on
        uc.mem_write(RETURN, b"\x00\xbf" if self.arm else b"\x13\x00\x00\x00")  # a nop to stop at
        self.data = self.symbols["vdc_module"]
        self.stack_top = RAM + RAM_SIZE - 64  # 64 bytes above it: the out-arguments
        self.out_word = self.stack_top
        self.stack_floor = RAM + RAM_SIZE - (64 << 10)  # painted, to find the peak
        uc.mem_write(self.stack_floor, bytes([STACK_PAINT]) * (self.stack_top - self.stack_floor))
        self.instructions, self._hook = 0, None
        self._block_sizes: dict[tuple[int, int], int] = {}

    def count(self, on: bool) -> None:
        """Count the executed instructions into self.instructions (a hook per translated block: the
        emulation runs some twenty times slower while on)."""
        if on and self._hook is None:
            lengths = _thumb_lengths if self.arm else _riscv_lengths

            def on_block(uc_, address, size, _):
                n = self._block_sizes.get((address, size))
                if n is None:
                    n = self._block_sizes[(address, size)] = lengths(bytes(uc_.mem_read(address, size)))
                self.instructions += n

            self._hook = self.uc.hook_add(unicorn.UC_HOOK_BLOCK, on_block)
        elif not on and self._hook is not None:
            self.uc.hook_del(self._hook)
            self._hook = None

    def call(self, name: str, ints=(), doubles=()) -> int:
        """Call a harness function with integer/pointer and double arguments; its int result.
        self.instructions grows by the instructions it executed; EmulationError where it faults."""
        try:
            return self._call(name, ints, doubles)
        except unicorn.UcError as exc:
            pc = self.uc.reg_read(arm.UC_ARM_REG_PC if self.arm else rv.UC_RISCV_REG_PC)
            raise EmulationError(f"{self.image.elf.name}: {name} faulted at pc {pc:#x}: {exc}") from None

    def _call(self, name: str, ints, doubles) -> int:
        uc, fn = self.uc, self.symbols[name]
        if self.arm:
            for i, v in enumerate(ints):
                uc.reg_write(arm.UC_ARM_REG_R0 + i, v)
            for i, v in enumerate(doubles):
                uc.reg_write(arm.UC_ARM_REG_D0 + i, struct.unpack("<Q", struct.pack("<d", v))[0])
            uc.reg_write(arm.UC_ARM_REG_SP, self.stack_top)
            uc.reg_write(arm.UC_ARM_REG_LR, RETURN | 1)
            uc.emu_start(fn | 1, RETURN)
            return struct.unpack("<i", struct.pack("<I", uc.reg_read(arm.UC_ARM_REG_R0) & 0xFFFFFFFF))[0]
        for i, v in enumerate(ints):
            uc.reg_write(rv.UC_RISCV_REG_A0 + i, v)
        for i, v in enumerate(doubles):
            uc.reg_write(rv.UC_RISCV_REG_FA0 + i, struct.unpack("<Q", struct.pack("<d", v))[0])
        uc.reg_write(rv.UC_RISCV_REG_SP, self.stack_top)
        uc.reg_write(rv.UC_RISCV_REG_RA, RETURN)
        uc.emu_start(fn, RETURN)
        return struct.unpack("<i", struct.pack("<I", uc.reg_read(rv.UC_RISCV_REG_A0) & 0xFFFFFFFF))[0]

    def read(self, address: int, size: int) -> bytes:
        return bytes(self.uc.mem_read(address, size))

    def write(self, address: int, data: bytes) -> None:
        self.uc.mem_write(address, data)

    def stack_peak(self) -> int:
        """Bytes of stack the calls so far used at most: the painted region's untouched part is free."""
        painted = np.frombuffer(self.read(self.stack_floor, self.stack_top - self.stack_floor), dtype=np.uint8)
        used = np.flatnonzero(painted != STACK_PAINT)
        return 0 if used.size == 0 else int(self.stack_top - (self.stack_floor + used[0]))


class Controller:
    """The module controller in the emulated part, by its FMI variable names (the firmware's own
    table): the same model calls as the FMU wrapper makes on the same FMI calls."""

    KIND = {0: None, 1: "<d", 2: "<q"}

    def __init__(self, image: Image, names: dict[str, int]):
        """names: variable name → value reference (fmus/variables.py)."""
        self.core = core = Core(image)
        real = core.call("vdc_real_size")
        self._real = "<f" if real == 4 else "<d"
        self.at: dict[str, tuple[int, str]] = {}  # name → offset in vdc_module, struct format
        for name, vr in names.items():
            offset = core.call("vdc_variable", ints=(vr, core.out_word))
            kind = struct.unpack("<i", core.read(core.out_word, 4))[0]
            self.at[name] = (offset, self.KIND[kind] or self._real)
        self._size = max(o + struct.calcsize(f) for o, f in self.at.values())
        core.call("vdc_reset")
        self.dirty = True
        self.counts: dict[str, list[int]] = {}  # while the core counts: each call's instructions by what it did

    def _call(self, label: str, name: str, **args) -> int:
        before = self.core.instructions
        result = self.core.call(name, **args)
        if self.core._hook is not None:
            self.counts.setdefault(label, []).append(self.core.instructions - before)
        return result

    def set(self, values: dict[str, float]) -> None:
        for name, v in values.items():
            offset, fmt = self.at[name]
            self.core.write(self.core.data + offset, struct.pack(fmt, int(v) if fmt == "<q" else v))
        self.dirty = True

    def get(self, names, label: str = "evaluate") -> np.ndarray:
        """The outputs; label names what the evaluation follows (a tick's readings, a B, a D) in counts."""
        if self.dirty:
            self._call(label, "vdc_evaluate")
            self.dirty = False
        raw = self.core.read(self.core.data, self._size)
        return np.array([struct.unpack_from(self.at[name][1], raw, self.at[name][0])[0] for name in names])

    def initialize(self) -> None:
        if self.core.call("vdc_initialize"):
            raise RuntimeError(f"the controller refused its parameters: {self.message()}")
        self.dirty = True

    def step(self, t: float, h: float) -> None:
        if self.dirty:  # as the wrapper: the step starts from the outputs of the inputs as they are
            self._call("evaluate", "vdc_evaluate")
        if self._call("step", "vdc_step", doubles=(t, h)):
            raise RuntimeError(f"vdc_step failed at t = {t}: {self.message()}")
        self.dirty = True

    def message(self) -> str:
        raw = self.core.read(self.core.symbols["vdc_message"], 160)
        return raw.split(b"\0", 1)[0].decode(errors="replace")
