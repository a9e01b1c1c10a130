"""Where the exact kernel's time goes: Linux ``perf`` samples per jitted function.

numba's JIT code has no symbols for ``perf``; the ``run`` step writes them
(``/tmp/perf-<pid>.map``, which ``perf report`` reads) and a copy of each function's
machine code, which the ``report`` step disassembles (``objdump``) to tell how many
samples sit on ``push`` instructions, i.e. on marshalling the arguments of calls
between jitted functions (numba passes every array as its unpacked struct). Usage::

    NUMBA_CACHE_DIR=$(mktemp -d) perf record -o /tmp/k.data \\
        python benchmarks/perf_kernel.py run table2 20 160 3000 --code /tmp/k.code
    python benchmarks/perf_kernel.py report /tmp/k.data --code /tmp/k.code

``run`` advances one lane of ``robot`` at ``f`` Hz and ``V`` volts for ``n`` calls of
10 s each (a leg-module robot such as ``hexapod_modules`` runs the sagittal kernel). An
empty ``NUMBA_CACHE_DIR`` makes numba compile afresh: only freshly compiled code has the
function table (code loaded from the on-disk cache lists no functions, and every sample
would be unattributed). ``report`` prints the kernel's samples (jitted code and libm)
per function.
"""

from __future__ import annotations

import argparse
import collections
import ctypes
import os
import pickle
import re
import subprocess
import sys
import tempfile


def run(robot: str, f: float, v: float, n: int, code_path: str) -> None:
    from milligym.physics import BatchSimulator, get_robot
    from milligym.physics import kernels as K
    from milligym.physics.sagittal import SagittalRobot

    model = get_robot(robot)
    b = BatchSimulator([model], parallel=False)
    b.advance(f, v, 1.0, check_inputs=False)
    entry = K.sag_advance_serial if isinstance(model, SagittalRobot) else K.advance_serial
    lib = entry.overloads[entry.signatures[0]].library
    found = []
    for fn in lib._final_module.functions:
        if fn.is_declaration:
            continue
        addr = lib.get_pointer_to_function(fn.name)
        if addr:
            m = re.search(r"kernels\d+(\w+?)B\d", fn.name)
            name = m.group(1) if m else fn.name[:60]
            if any(name == other for _, other in found):
                name = f"{name}~{len(found)}"  # another specialisation of the same function
            found.append((addr, name))
    found.sort()
    code = {}
    with open(f"/tmp/perf-{os.getpid()}.map", "w") as fh:
        for k, (addr, name) in enumerate(found):
            size = found[k + 1][0] - addr if k + 1 < len(found) else 0x4000
            size = min(size, 0x40000)
            fh.write(f"{addr:x} {size:x} {name}\n")
            code[name] = (addr, ctypes.string_at(addr, size))
    with open(code_path, "wb") as fh:
        pickle.dump(code, fh)
    for _ in range(n):
        b.advance(f, v, 10.0, check_inputs=False)


def report(data: str, code_path: str) -> None:
    with open(code_path, "rb") as fh:
        code = pickle.load(fh)
    script = subprocess.run(
        ["perf", "script", "-i", data, "-F", "ip,sym,dso"], capture_output=True, text=True
    ).stdout
    samples: dict[str, collections.Counter] = collections.defaultdict(collections.Counter)
    libm: collections.Counter = collections.Counter()
    for line in script.splitlines():
        parts = line.split()
        if len(parts) < 3:
            continue
        if "libm" in parts[-1]:
            libm[parts[1]] += 1
        elif parts[1] in code:
            samples[parts[1]][int(parts[0], 16)] += 1
    rows = []
    for name, (addr, blob) in code.items():
        if name not in samples:
            continue
        with tempfile.NamedTemporaryFile(suffix=".bin") as tmp:
            tmp.write(blob)
            tmp.flush()
            dis = subprocess.run(
                [
                    "objdump",
                    "-D",
                    "-b",
                    "binary",
                    "-mi386:x86-64",
                    f"--adjust-vma={addr:#x}",
                    tmp.name,
                ],
                capture_output=True,
                text=True,
            ).stdout
        total = push = 0
        for line in dis.splitlines():
            head = line.split(":")[0].strip()
            try:
                at = int(head, 16)
            except ValueError:
                continue
            c = samples[name].get(at, 0)
            total += c
            push += c if "\tpush" in line else 0
        rows.append((total, push, name))
    kernel = sum(r[0] for r in rows) + sum(libm.values())
    pushes = sum(r[1] for r in rows)
    print(f"kernel samples {kernel} (jitted code + libm); argument pushes {pushes / kernel:.0%}")
    for total, push, name in sorted(rows, reverse=True):
        if total >= 0.005 * kernel:
            print(f"  {name:24s} {total / kernel:6.1%}  (pushes {push / kernel:5.1%})")
    for name, c in libm.most_common():
        if c >= 0.005 * kernel:
            print(f"  libm {name:19s} {c / kernel:6.1%}")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="cmd", required=True)
    p_run = sub.add_parser("run")
    p_run.add_argument("robot")
    p_run.add_argument("frequency_hz", type=float)
    p_run.add_argument("voltage_v", type=float)
    p_run.add_argument("calls", type=int)
    p_run.add_argument("--code", required=True)
    p_rep = sub.add_parser("report")
    p_rep.add_argument("data")
    p_rep.add_argument("--code", required=True)
    args = parser.parse_args(argv)
    if args.cmd == "run":
        run(args.robot, args.frequency_hz, args.voltage_v, args.calls, args.code)
    else:
        report(args.data, args.code)
    return 0


if __name__ == "__main__":
    sys.exit(main())
