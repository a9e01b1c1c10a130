"""``python -m milligym.calibrate``: the calibration tool (:mod:`milligym.calibration`).

A thin alias kept for the command line and for code that imports from here.
"""

from __future__ import annotations

import sys

from milligym.calibration import *  # noqa: F403
from milligym.calibration import __all__  # noqa: F401
from milligym.calibration.__main__ import main
from milligym.calibration.report import write_report  # noqa: F401

if __name__ == "__main__":
    sys.exit(main())
