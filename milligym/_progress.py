"""A counting progress bar for long jobs: tqdm if installed, else plain lines or silence."""

from __future__ import annotations

import sys
from collections.abc import Callable


def counter_bar(
    total: int, desc: str, unit: str, enabled: bool = True, plain_every: int | None = None
) -> Callable[..., None]:
    """``update(n, close=False, note="")`` advances by ``n`` items (``close=True`` ends the
    bar; ``note`` is shown beside it, e.g. the best objective so far).

    Without tqdm, a line ``desc: done/total note`` goes to stderr every ``plain_every``
    items and at the close; ``plain_every=None`` stays silent.
    """
    if not enabled:
        return lambda n, close=False, note="": None
    try:
        from tqdm import tqdm
    except ImportError:
        if plain_every is None:
            return lambda n, close=False, note="": None
        done = [0]

        def update_plain(n: int, close: bool = False, note: str = "") -> None:
            done[0] += n
            if close or done[0] % plain_every < n:
                suffix = f" {note}" if note else ""
                print(f"{desc}: {done[0]}/{total}{suffix}", file=sys.stderr, flush=True)

        return update_plain
    bar = tqdm(total=total, desc=desc, unit=unit)

    def update(n: int, close: bool = False, note: str = "") -> None:
        bar.update(n)
        if note:
            bar.set_postfix_str(note)
        if close:
            bar.close()

    return update
