"""Fit a colorizer's chroma gains on recordings it never saw, and write the checkpoint with them.

The code is :mod:`lidarenh.tools.calibrate_chroma`; this file is its command line.
"""

import sys

from lidarenh.tools.calibrate_chroma import main

if __name__ == "__main__":
    sys.exit(main())
