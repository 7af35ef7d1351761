"""Timing helpers shared by the performance benchmarks: repeats, medians, spread, machine.

Every figure is a median over repeats with its spread (interquartile range), in wall
time and in CPU time of this process. On a shared machine the wall figure moves with
the load of the other processes; the CPU figure much less, so both are reported.
A fixed *reference workload* (an FFT and a matrix product whose code never changes)
is timed in the same run: the regression check compares each stage's time relative
to it, so a slower or busier machine does not read as a regression.
"""

from __future__ import annotations

import os
import platform
import resource
import statistics
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass

import numpy as np


@dataclass(frozen=True)
class Timing:
    """Repeated measurements of one stage (seconds per call).

    Attributes:
        median_s: median wall time per call (s).
        q1_s, q3_s: first and third quartiles of the wall time (s).
        cpu_median_s: median CPU time of this process per call (s; all its threads).
        repeats: number of timed calls.
    """

    median_s: float
    q1_s: float
    q3_s: float
    cpu_median_s: float
    repeats: int

    @property
    def per_s(self) -> float:
        """Calls per second at the median wall time."""
        return 1.0 / self.median_s if self.median_s > 0 else float("inf")

    def to_dict(self) -> dict[str, float]:
        d = asdict(self)
        d["per_s"] = self.per_s
        return d

    def ms(self) -> str:
        """``median [q1–q3] ms`` for tables."""
        return f"{self.median_s * 1e3:.2f} [{self.q1_s * 1e3:.2f}–{self.q3_s * 1e3:.2f}]"


def summarise(wall: list[float], cpu: list[float]) -> Timing:
    q1, _, q3 = np.percentile(wall, [25, 50, 75])
    return Timing(
        median_s=float(statistics.median(wall)),
        q1_s=float(q1),
        q3_s=float(q3),
        cpu_median_s=float(statistics.median(cpu)),
        repeats=len(wall),
    )


def time_calls(fn: Callable[[], object], repeats: int, warmup: int = 1) -> Timing:
    """Time ``repeats`` calls of ``fn`` after ``warmup`` untimed ones."""
    for _ in range(warmup):
        fn()
    wall, cpu = [], []
    for _ in range(repeats):
        c0, t0 = time.process_time(), time.perf_counter()
        fn()
        wall.append(time.perf_counter() - t0)
        cpu.append(time.process_time() - c0)
    return summarise(wall, cpu)


def time_side_by_side(
    fns: dict[str, Callable[[], object]], repeats: int, warmup: int = 1
) -> dict[str, Timing]:
    """Time several variants round-robin (each repeat runs every variant back to back).

    The load of a shared machine then hits all variants alike and ratios of medians
    are fair.
    """
    for fn in fns.values():
        for _ in range(warmup):
            fn()
    wall: dict[str, list[float]] = {k: [] for k in fns}
    cpu: dict[str, list[float]] = {k: [] for k in fns}
    for _ in range(repeats):
        for k, fn in fns.items():
            c0, t0 = time.process_time(), time.perf_counter()
            fn()
            wall[k].append(time.perf_counter() - t0)
            cpu[k].append(time.process_time() - c0)
    return {k: summarise(wall[k], cpu[k]) for k in fns}


_REF_RNG = np.random.default_rng(12345)
_REF_SIGNAL = _REF_RNG.standard_normal((256, 4096)).astype(np.float32)
_REF_MATRIX = _REF_RNG.standard_normal((384, 384))


def reference_workload() -> None:
    """A fixed workload standing in for 'this machine, right now' (about 20 ms).

    numpy only (single-threaded FFT, BLAS for one product): its code does not change
    with fusionodom's, so stage times divided by it compare across machines and loads.
    """
    np.fft.rfft(_REF_SIGNAL, axis=-1)
    _REF_MATRIX @ _REF_MATRIX


def cpu_model() -> str:
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as f:
            for line in f:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def machine() -> dict[str, object]:
    """What the numbers were measured on (torch is imported to read its threads)."""
    import torch

    return {
        "cpu": cpu_model(),
        "cores": os.cpu_count(),
        "torch_threads": torch.get_num_threads(),
        "torch": torch.__version__,
        "numpy": np.__version__,
        "python": platform.python_version(),
        "load_average_1min": round(os.getloadavg()[0], 2),
    }


def peak_rss_mib() -> float:
    """Peak resident memory of this process so far (MiB; Linux reports KiB)."""
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def current_rss_mib() -> float:
    """Resident memory of this process now (MiB)."""
    try:
        with open("/proc/self/statm", encoding="utf-8") as f:
            pages = int(f.read().split()[1])
        return pages * os.sysconf("SC_PAGE_SIZE") / 2**20
    except OSError:
        return float("nan")
