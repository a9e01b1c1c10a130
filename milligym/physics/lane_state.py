"""A lane's dynamic state as a value, and the copies of it both batch simulators make.

:class:`LaneState` is what ``snapshot()`` returns and ``restore()`` takes (the planners
and oracles branch from it); :class:`LaneStateCopies` implements snapshot, restore and
lane-to-lane copies once, over a simulator's ``x`` (float) and ``ix`` (int) state rows.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import NamedTuple

import numpy as np


class LaneState(NamedTuple):
    """One lane's dynamic state (``snapshot()`` of either batch simulator): the kernel's
    float and int state rows (the foot's position is a row of ``x``)."""

    x: np.ndarray
    ix: np.ndarray


class LaneStateCopies:
    """``snapshot`` / ``restore`` / ``copy_state`` over the rows of ``self.x`` and
    ``self.ix``. A simulator whose state rows name per-lane tables overrides
    :meth:`_keep_lane_fields` to keep each lane's own after a copy."""

    x: np.ndarray
    ix: np.ndarray
    #: which kernel's state the rows hold (named in errors)
    lane_kind = "symmetric"

    def snapshot(self, lane: int) -> LaneState:
        """The dynamic state of lane ``lane`` (a copy): restoring it into a lane with the
        same robot and terrain continues the trajectory bit for bit."""
        return LaneState(x=self.x[lane].copy(), ix=self.ix[lane].copy())

    def restore(self, lanes: Sequence[int] | np.ndarray | int, state: LaneState) -> None:
        """Write ``state`` (from :meth:`snapshot`) into ``lanes``; their robot and terrain
        stay as set (give them the snapshot's with ``set_lane`` or ``copy_lane``)."""
        idx = np.atleast_1d(np.asarray(lanes, dtype=np.int64))
        nx, ni = self.x.shape[1:], self.ix.shape[1:]
        if state.x.shape != nx or state.ix.shape != ni:
            raise ValueError(
                f"state must hold x of shape {nx} and ix of shape {ni} (a {self.lane_kind} "
                f"lane's), got {state.x.shape} and {state.ix.shape}"
            )
        self.x[idx] = state.x
        self.ix[idx] = state.ix
        self._keep_lane_fields(idx)

    def copy_state(
        self, sources: Sequence[int] | np.ndarray, targets: Sequence[int] | np.ndarray
    ) -> None:
        """Copy the dynamic state of lanes ``sources`` onto lanes ``targets`` (pairwise;
        the targets must hold the same robot and terrain as their sources)."""
        src = np.asarray(sources, dtype=np.int64)
        dst = np.asarray(targets, dtype=np.int64)
        self.x[dst] = self.x[src]
        self.ix[dst] = self.ix[src]
        self._keep_lane_fields(dst)

    def _keep_lane_fields(self, lanes: np.ndarray) -> None:
        """Re-assert what a copied state must not change in ``lanes`` (nothing here)."""
