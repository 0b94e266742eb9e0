"""The machine's peak double-precision rate: nominal from /proc/cpuinfo, and measured by a loop of FMAs.

Nominal peak = physical cores × clock × flops per cycle per core, where flops per cycle = doubles
per vector register (8 with avx512f, 4 with avx/avx2, 2 with sse2) × 2 with FMA (a fused
multiply-add is two flops) × 2 vector FMA pipes per core (every x86 core with FMA since Intel's
Haswell and AMD's Zen 2; AMD's Zen 1, family 0x17 below model 0x30, splits a 256-bit operation over
its two 128-bit pipes, so it counts one). The clock is /proc/cpuinfo's `cpu MHz`: under a
hypervisor (the `hypervisor` flag) that is the host's reported rate, usually its base clock, not
its boost.

Measured peak: a loop of `CHAINS` independent chains of packed FMAs (`llvm.fma` on vectors as wide
as the registers), written in LLVM IR and compiled for this CPU by llvmlite, run on 1 and on all
cores at once (a thread per core; ctypes lets go of the GIL). Its rate divided by the nominal
flops per cycle is the clock the cores ran it at.

Run: `python benchmarks/kernel_peak.py` (a few seconds); `benchmarks/kernel_flops.py` prints it
beside the kernel's rate.
"""

from __future__ import annotations

import ctypes
import re
import threading
import time
from pathlib import Path
from typing import NamedTuple

CHAINS = 12
"""Independent FMA chains: enough to cover an FMA's latency (4-5 cycles) on two pipes."""

PIPES = 2
"""Vector FMA pipes per core assumed for the nominal peak (module docstring)."""


class Cpu(NamedTuple):
    """What /proc/cpuinfo says of the machine: `cores` physical cores, `mhz` [MHz] the mean `cpu MHz`,
    `width` doubles per vector register, `fma` whether it fuses, `pipes` FMA pipes per core,
    `name` the model name, `hypervisor` whether it runs under one."""

    name: str
    cores: int
    mhz: float
    width: int
    fma: bool
    pipes: int
    hypervisor: bool

    @property
    def flops_per_cycle(self) -> int:
        """Double-precision flops per cycle per core: width × (2 with FMA) × pipes."""
        return self.width * (2 if self.fma else 1) * self.pipes

    @property
    def nominal_peak(self) -> float:
        """cores × clock × flops per cycle [flop/s]."""
        return self.cores * self.mhz * 1e6 * self.flops_per_cycle


def read_cpu(text: str | None = None) -> Cpu:
    """Parse /proc/cpuinfo (or `text` of its format) into a `Cpu`."""
    text = Path("/proc/cpuinfo").read_text() if text is None else text
    processors = [block for block in text.strip().split("\n\n") if block.strip()]
    fields = [dict(_field(line) for line in block.splitlines() if ":" in line) for block in processors]
    if not fields:
        raise ValueError("/proc/cpuinfo names no processor")
    flags = set(fields[0].get("flags", "").split())
    cores = {(f.get("physical id", "0"), f.get("core id", str(i))) for i, f in enumerate(fields)}
    width = 8 if "avx512f" in flags else 4 if "avx" in flags else 2
    family, model = int(fields[0].get("cpu family", "0")), int(fields[0].get("model", "0"))
    zen1 = fields[0].get("vendor_id") == "AuthenticAMD" and family == 0x17 and model < 0x30
    return Cpu(
        name=fields[0].get("model name", "?"),
        cores=len(cores),
        mhz=sum(float(f.get("cpu MHz", "nan")) for f in fields) / len(fields),
        width=width,
        fma="fma" in flags,
        pipes=1 if zen1 else PIPES,
        hypervisor="hypervisor" in flags,
    )


def _field(line: str) -> tuple[str, str]:
    key, _, value = line.partition(":")
    return key.strip(), value.strip()


def fma_loop_ir(width: int, chains: int = CHAINS) -> str:
    """LLVM IR of `void fma_loop(i64 n, double m, double c, double* out)`: `chains` vectors of `width`
    doubles, each updated x = fma(x, m, c) n times, their sum stored in out[0 : width]."""
    vec = f"<{width} x double>"
    lines = [
        f"declare {vec} @llvm.fma.v{width}f64({vec}, {vec}, {vec})",
        "define void @fma_loop(i64 %n, double %m, double %c, double* %out) {",
        "entry:",
        f"  %m0 = insertelement {vec} undef, double %m, i32 0",
        f"  %mv = shufflevector {vec} %m0, {vec} undef, <{width} x i32> zeroinitializer",
        f"  %c0 = insertelement {vec} undef, double %c, i32 0",
        f"  %cv = shufflevector {vec} %c0, {vec} undef, <{width} x i32> zeroinitializer",
        "  br label %loop",
        "loop:",
        "  %i = phi i64 [0, %entry], [%i.next, %loop]",
    ]
    for a in range(chains):
        lines.append(f"  %a{a} = phi {vec} [%cv, %entry], [%a{a}.next, %loop]")
    for a in range(chains):
        lines.append(f"  %a{a}.next = call {vec} @llvm.fma.v{width}f64({vec} %a{a}, {vec} %mv, {vec} %cv)")
    lines += [
        "  %i.next = add i64 %i, 1",
        "  %done = icmp sge i64 %i.next, %n",
        "  br i1 %done, label %exit, label %loop",
        "exit:",
    ]
    total = "%a0.next"
    for a in range(1, chains):
        lines.append(f"  %s{a} = fadd {vec} {total}, %a{a}.next")
        total = f"%s{a}"
    lines += [
        f"  %p = bitcast double* %out to {vec}*",
        f"  store {vec} {total}, {vec}* %p, align 8",
        "  ret void",
        "}",
    ]
    return "\n".join(lines) + "\n"


class FmaLoop:
    """The FMA loop compiled for this CPU: `run(n)` runs it n times round [s of wall time]; `flops(n)`
    is what that computes; `asm` its assembly (to check it is packed FMAs)."""

    def __init__(self, width: int, chains: int = CHAINS):
        import llvmlite.binding as llvm  # numba's code generator; loaded only when measuring

        llvm.initialize_native_target()
        llvm.initialize_native_asmprinter()
        target = llvm.Target.from_default_triple()
        machine = target.create_target_machine(
            cpu=llvm.get_host_cpu_name(), features=llvm.get_host_cpu_features().flatten(), opt=2
        )
        module = llvm.parse_assembly(fma_loop_ir(width, chains))
        module.verify()
        self.asm = machine.emit_assembly(module)
        self._engine = llvm.create_mcjit_compiler(module, machine)
        self._engine.finalize_object()
        kind = ctypes.CFUNCTYPE(None, ctypes.c_int64, ctypes.c_double, ctypes.c_double, ctypes.POINTER(ctypes.c_double))
        self._call = kind(self._engine.get_function_address("fma_loop"))
        self.width, self.chains = width, chains
        self._out = [(ctypes.c_double * width)() for _ in range(64)]

    def flops(self, n: int) -> float:
        return 2.0 * self.width * self.chains * n

    def run(self, n: int, slot: int = 0) -> float:
        start = time.perf_counter()
        self._call(n, 0.999999, 1e-6, self._out[slot])
        return time.perf_counter() - start

    def packed_fmas(self) -> int:
        """Packed FMA instructions in the compiled loop."""
        return len(re.findall(r"\bvfn?m(?:add|sub)\d*pd\b", self.asm))


class Rate(NamedTuple):
    """A measured rate: per second of wall time, and per second of CPU time of the threads that ran."""

    wall: float
    cpu: float


def measured_peak(loop: FmaLoop, threads: int, n: int = 20_000_000, rounds: int = 3) -> Rate:
    """The best rates [flop/s] of `threads` threads each running the loop n times at once: over the
    wall time, and per CPU-second (on a shared machine the wall rate counts the neighbours' turns)."""
    best = Rate(0.0, 0.0)
    for _ in range(rounds):
        cpu = [0.0] * threads

        def one(slot, cpu=cpu):
            start = time.thread_time()
            loop.run(n, slot)
            cpu[slot] = time.thread_time() - start

        workers = [threading.Thread(target=one, args=(slot,)) for slot in range(threads)]
        start = time.perf_counter()
        for worker in workers:
            worker.start()
        for worker in workers:
            worker.join()
        wall = time.perf_counter() - start
        best = Rate(max(best.wall, threads * loop.flops(n) / wall), max(best.cpu, threads * loop.flops(n) / sum(cpu)))
    return best


def describe(cpu: Cpu, one: Rate | None = None, every: Rate | None = None) -> list[str]:
    """Lines saying the nominal peak and how it was got, and the measured ones if given [flop/s]."""
    lines = [
        f"CPU: {cpu.name}, {cpu.cores} physical cores, cpu MHz {cpu.mhz:.0f}"
        + (" (under a hypervisor: the host's reported clock)" if cpu.hypervisor else ""),
        f"vector width {cpu.width} doubles, FMA {'yes' if cpu.fma else 'no'}, {cpu.pipes} FMA pipes per core assumed:"
        f" {cpu.flops_per_cycle} flops/cycle/core",
        f"nominal peak: {cpu.cores} cores x {cpu.mhz / 1e3:.3f} GHz x {cpu.flops_per_cycle} flops/cycle"
        f" = {cpu.nominal_peak / 1e9:.1f} GFLOP/s",
    ]
    if one is not None and every is not None:
        lines.append(
            f"measured peak (FMA loop): {one.wall / 1e9:.1f} GFLOP/s on 1 core, {every.wall / 1e9:.1f} GFLOP/s on"
            f" {cpu.cores} (wall); {one.cpu / 1e9:.1f} GFLOP per CPU-second on 1 core, {every.cpu / 1e9:.1f} on"
            f" {cpu.cores}: an implied clock of {one.cpu / cpu.flops_per_cycle / 1e9:.2f} GHz while running"
        )
    return lines


def main() -> None:
    cpu = read_cpu()
    loop = FmaLoop(cpu.width)
    print(f"FMA loop: {loop.packed_fmas()} packed FMA instructions per round ({loop.chains} chains)")
    one, every = measured_peak(loop, 1), measured_peak(loop, cpu.cores)
    print("\n".join(describe(cpu, one, every)))


if __name__ == "__main__":
    main()
