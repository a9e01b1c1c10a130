"""numba's on-disk cache must never serve a kernel that its source no longer matches."""

import inspect
import os
import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest
from numba.core.registry import CPUDispatcher

import milligym
import milligym.analysis.gait_map
import milligym.calibrate
import milligym.envs.task
import milligym.physics.batch
import milligym.physics.tables
from milligym.physics import kernels

PACKAGE = Path(milligym.__file__).resolve().parent


def test_every_jitted_function_lives_in_the_kernel_module():
    """numba keys its cache on the compiled function's own file: a helper in another
    file could be edited without invalidating the kernels that inline or call it."""
    jitted = []
    for module in list(sys.modules.values()):
        name = getattr(module, "__name__", "")
        if not name.startswith("milligym"):
            continue
        for obj in vars(module).values():
            if isinstance(obj, CPUDispatcher):
                jitted.append((name, obj.py_func.__module__, obj.py_func.__name__))
    assert jitted
    outside = [j for j in jitted if j[1] != "milligym.physics.kernels"]
    assert not outside, outside
    uncached = [
        name
        for name, d in vars(kernels).items()
        if isinstance(d, CPUDispatcher) and type(d._cache).__name__ == "NullCache"
    ]
    assert not uncached, f"kernels without cache=True: {uncached}"


SCRIPT = textwrap.dedent("""
    import sys
    # import the copied package, not an editable install (its finder sits on meta_path)
    sys.meta_path = [f for f in sys.meta_path
                     if "__editable__" not in getattr(type(f), "__module__", "")]
    sys.path.insert(0, sys.argv[1])
    import milligym
    assert milligym.__file__.startswith(sys.argv[1]), milligym.__file__
    r = milligym.simulate("table2", 2.0, 160.0, 2.0)
    print(repr(r.energy_j))
""")


@pytest.mark.slow
def test_edited_helper_is_recompiled(tmp_path):
    """Copy the package, run it (filling a cache), edit a helper, run again: the result
    must follow the edit (two cold compiles: about 2 minutes)."""
    copy = tmp_path / "src" / "milligym"
    shutil.copytree(PACKAGE, copy, ignore=shutil.ignore_patterns("__pycache__"))
    env = {
        **os.environ,
        "PYTHONPATH": str(tmp_path / "src"),
        "NUMBA_CACHE_DIR": str(tmp_path / "cache"),
    }

    def run() -> float:
        proc = subprocess.run(
            [sys.executable, "-c", SCRIPT, str(tmp_path / "src")],
            capture_output=True,
            text=True,
            env=env,
            timeout=900,
        )
        assert proc.returncode == 0, proc.stderr[-2000:]
        return float(proc.stdout.strip().splitlines()[-1])

    before = run()
    kernel_file = copy / "physics" / "kernels.py"
    source = kernel_file.read_text()
    helper = inspect.getsource(kernels._signed_energy)
    assert "e = 0.5 * c * dv * dv" in helper
    kernel_file.write_text(source.replace("e = 0.5 * c * dv * dv", "e = 0.25 * c * dv * dv"))
    after = run()
    assert after == pytest.approx(before / 2, rel=1e-12)
