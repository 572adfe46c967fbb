"""Per-scan colorization scores of a checkpoint on held-out scans, against both baselines.

The code is :mod:`lidarenh.tools.colorize_holdout`; this file is its command line.
"""

import sys

from lidarenh.tools.colorize_holdout import main

if __name__ == "__main__":
    sys.exit(main())
