"""A notice while numba compiles the kernels on first use.

The kernels are compiled once per machine (and after an update of milligym) and cached on
disk (``cache=True``); a cold compile takes tens of seconds, a warm cache loads in under a
second. The first call of each kernel in a process runs under :func:`first_call_notice`:
if it has not returned after ``delay_s``, a line on stderr says what is happening, and
another every ``every_s`` until it is done, so a first ``env.step`` never waits in silence.
"""

from __future__ import annotations

import sys
import threading
import time
from collections.abc import Iterator
from contextlib import contextmanager

_seen: set[str] = set()
_lock = threading.Lock()


@contextmanager
def first_call_notice(name: str, delay_s: float = 2.0, every_s: float = 10.0) -> Iterator[None]:
    """Wrap the first call of kernel ``name`` in this process (later calls: no-op)."""
    with _lock:
        first = name not in _seen
        _seen.add(name)
    if not first:
        yield
        return
    done = threading.Event()
    started = time.perf_counter()
    noticed = []

    def watch() -> None:
        if done.wait(delay_s):
            return
        noticed.append(True)
        print(
            f"milligym: compiling the simulator kernel {name} for this machine (first use, "
            "or milligym changed); this takes about a minute once and is cached afterwards",
            file=sys.stderr,
            flush=True,
        )
        while not done.wait(every_s):
            elapsed = time.perf_counter() - started
            print(f"milligym: still compiling ({elapsed:.0f} s)", file=sys.stderr, flush=True)

    watcher = threading.Thread(target=watch, name="milligym-jit-notice", daemon=True)
    watcher.start()
    try:
        yield
    finally:
        done.set()
        watcher.join()
        if noticed:
            elapsed = time.perf_counter() - started
            print(f"milligym: {name} ready after {elapsed:.0f} s", file=sys.stderr, flush=True)
