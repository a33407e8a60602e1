"""Where a run trained: the facts outside its settings that still change its weights.

BenchMARL's training on the CPU is bit-identical at one torch thread count on one machine
and differs at another (reproduce/notebook/methods_and_machines.md, "Reruns and machines").
The cache key holds only settings, so a solo phase trained again where the kernels or
threads differ is another draw of the same experiment; the records (a solo phase's ``run.json``, a
reproduce job's ``status.json``) name these facts so the two can be told apart.
"""
from __future__ import annotations

import os
import platform
from pathlib import Path
from typing import Any, Dict

import torch

CPU_INFO = Path("/proc/cpuinfo")


def cpu_model() -> str:
    """The CPU's model name (Linux: ``/proc/cpuinfo``), else what ``platform`` says."""
    if CPU_INFO.is_file():
        for line in CPU_INFO.read_text(errors="replace").splitlines():
            if line.lower().startswith("model name") and ":" in line:
                return line.split(":", 1)[1].strip()
    return platform.processor() or platform.machine()


def machine_facts() -> Dict[str, Any]:
    """Host, CPU model, the vector instructions torch's CPU kernels use (``AVX2``,
    ``AVX512``, ...), cores, torch's intra-op threads now, torch, Python and OS versions."""
    return {
        "host": platform.node(),
        "cpu": cpu_model(),
        "cpu_capability": torch.backends.cpu.get_cpu_capability(),
        "cores": os.cpu_count(),
        "torch_threads": torch.get_num_threads(),
        "torch": torch.__version__,
        "python": platform.python_version(),
        "system": platform.platform(),
    }
