"""Downstream score: keypoint sampling -> KISS-ICP -> trajectory errors and the paper's tables.

The code is :mod:`lidarenh.tools.odometry`; this file is its command line.
"""

import sys

from lidarenh.tools.odometry import cli_main

if __name__ == "__main__":
    sys.exit(cli_main())
