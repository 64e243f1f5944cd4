"""The measurement head: device interfaces, pattern sequences, raw captures, decoding, head
calibration and triangulation.

This package never imports :mod:`cell`; it sees only what real hardware gives.
"""

import logging

logger = logging.getLogger("scancell.headdriver")
