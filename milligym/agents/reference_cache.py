"""Reference episodes kept on disk between benchmark runs.

Comparing a new trained policy with the tuned hand-coded switchers, the best constant
drive and the planning oracle replays the references on every held-out episode; for 500
episodes per entry that is most of a benchmark's time, and the references do not change
between runs of the same code on the same machine. A :class:`ReferenceCache` keeps them
in one pickle file, keyed by everything that determines them (the caller's key: the
policy, the task's options, the seeds), and bound to what the key cannot name: milligym's
code and data and the CPU numba compiles for (:mod:`milligym._provenance`). A file made
by other code or on another CPU is refused with a message, never silently reused or
overwritten; a reference computed once is written at once (atomically), so an
interrupted benchmark keeps what it had played. Several processes may share one file
(e.g. benchmarks of different runs at once): each write holds an exclusive lock on a
sidecar ``<file>.lock`` and merges what the others wrote since, so no entry is lost, and
a key another process has written meanwhile is read, not computed again.
"""

from __future__ import annotations

import pickle
from collections.abc import Callable, Hashable
from pathlib import Path
from typing import Any

from milligym._io import atomic_write_bytes, locked
from milligym._provenance import CODE_AND_DATA_SUFFIXES, machine_fingerprint, source_fingerprint

#: the layout of the file; a new layout is refused by older code and vice versa
CACHE_FORMAT = 1


def current_provenance() -> dict:
    """What every cached reference depends on besides its key."""
    return {
        "format": CACHE_FORMAT,
        "milligym_files": source_fingerprint(CODE_AND_DATA_SUFFIXES),
        "cpu": machine_fingerprint(),
    }


class ReferenceCache:
    """A pickle file of reference results keyed by what determines them.

    ``path=None`` keeps them in memory only (one run). ``entries`` is the dict itself
    (keys are any hashable, picklable values). Raises ``ValueError`` naming the file and
    the difference if ``path`` exists but is not a cache, or was made by other milligym
    code or data or on another CPU."""

    def __init__(self, path: str | Path | None) -> None:
        self.path = None if path is None else Path(path)
        self.provenance = current_provenance()
        self.entries: dict = {}
        if self.path is not None and self.path.exists():
            self.entries = self._load(self.path)

    def _load(self, path: Path) -> dict:
        advice = "delete it or give another file"
        try:
            data = pickle.loads(path.read_bytes())
        except Exception as error:  # noqa: BLE001 - any unreadable file is refused alike
            raise ValueError(f"{path}: not a reference cache ({error}); {advice}") from error
        if not isinstance(data, dict) or not isinstance(data.get("provenance"), dict):
            raise ValueError(f"{path}: not a reference cache of milligym; {advice}")
        theirs = data["provenance"]
        if theirs != self.provenance:
            differ = ", ".join(
                f"{k} {theirs.get(k)!r} (here {v!r})"
                for k, v in self.provenance.items()
                if theirs.get(k) != v
            )
            raise ValueError(
                f"{path} was made by other code or on another machine - {differ}: its "
                f"episodes may differ from the ones this code plays here; {advice}"
            )
        return data["entries"]

    def __contains__(self, key: Hashable) -> bool:
        return key in self.entries

    def get(self, key: Hashable, compute: Callable[[], Any]) -> Any:
        """The cached value of ``key``; else ``compute()``, kept and written at once.

        A key missing here is first looked up in the file (another process sharing it
        may have written it since this cache was opened)."""
        if key not in self.entries and self.path is not None:
            with self._locked():
                self._merge_from_file()
        if key not in self.entries:
            self.entries[key] = compute()
            self.save()
        return self.entries[key]

    def save(self) -> None:
        """Write every entry, merged with what other processes wrote to the file since
        (under the file's lock, atomically; nothing for an in-memory cache). Raises
        ``ValueError`` if the file was replaced meanwhile by one this cache refuses."""
        if self.path is None:
            return
        with self._locked():
            self._merge_from_file()
            payload = {"provenance": self.provenance, "entries": self.entries}
            atomic_write_bytes(self.path, pickle.dumps(payload))

    def _merge_from_file(self) -> None:
        """Add the file's entries that this cache lacks (a key's value is the same
        wherever it was computed: the provenance binds code, data and CPU)."""
        if self.path.exists():
            for key, value in self._load(self.path).items():
                self.entries.setdefault(key, value)

    def _locked(self):
        """An exclusive lock on ``<file>.lock`` for as long as the block runs."""
        return locked(self.path)


def options_key(kwargs: dict) -> str:
    """A stable key of a task's options (sorted; values by ``repr``, which names every
    field of the frozen course specs)."""
    return repr(sorted(kwargs.items()))
