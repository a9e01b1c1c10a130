"""What a measured result depends on besides its inputs: the package's files and the CPU.

Results kept on disk between runs (benchmark references, timing baselines) are only valid
for the code and the machine that made them: numba compiles the kernels for the host CPU,
and impact-rich episodes turn last-bit differences into other outcomes.
"""

from __future__ import annotations

import hashlib
from pathlib import Path

#: the package's files a result can depend on: its code and its data (tuned baselines,
#: calibrated presets, hyperparameters)
CODE_SUFFIXES = (".py",)
CODE_AND_DATA_SUFFIXES = (".py", ".json", ".csv")


def source_fingerprint(suffixes: tuple[str, ...] = CODE_SUFFIXES) -> str:
    """12 hex digits of SHA-256 over milligym's files ending in ``suffixes`` (names and
    bytes, in sorted path order). With the default, the Python sources: numba's cache
    is invalidated when they change."""
    root = Path(__file__).parent
    digest = hashlib.sha256()
    for path in sorted(p for p in root.rglob("*") if p.is_file() and p.suffix in suffixes):
        digest.update(path.relative_to(root).as_posix().encode())
        digest.update(path.read_bytes())
    return digest.hexdigest()[:12]


def machine_fingerprint() -> str:
    """The CPU numba compiles for: LLVM's host CPU name and 12 hex digits of SHA-256 over
    its feature string, e.g. ``"znver3/5b9981700002"``."""
    import llvmlite.binding as llvm

    features = llvm.get_host_cpu_features().flatten()
    return f"{llvm.get_host_cpu_name()}/{hashlib.sha256(features.encode()).hexdigest()[:12]}"
