"""A counting progress bar for long jobs: tqdm if installed, else plain lines or silence."""

from __future__ import annotations

import sys
from collections.abc import Callable


def counter_bar(
    total: int, desc: str, unit: str, enabled: bool = True, plain_every: int | None = None
) -> Callable[..., None]:
    """``update(n, close=False)`` advances by ``n`` items (``close=True`` ends the bar).

    Without tqdm, a line ``desc: done/total`` goes to stderr every ``plain_every`` items
    and at the close; ``plain_every=None`` stays silent.
    """
    if not enabled:
        return lambda n, close=False: None
    try:
        from tqdm import tqdm
    except ImportError:
        if plain_every is None:
            return lambda n, close=False: None
        done = [0]

        def update_plain(n: int, close: bool = False) -> None:
            done[0] += n
            if close or done[0] % plain_every < n:
                print(f"{desc}: {done[0]}/{total}", file=sys.stderr, flush=True)

        return update_plain
    bar = tqdm(total=total, desc=desc, unit=unit)

    def update(n: int, close: bool = False) -> None:
        bar.update(n)
        if close:
            bar.close()

    return update
