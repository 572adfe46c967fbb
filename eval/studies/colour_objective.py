"""Does the downstream-aware objective make a colorizer's keypoints more repeatable?

The code is :mod:`lidarenh.tools.studies.colour_objective`; this file is its command line.
"""

import sys

from lidarenh.tools.studies.colour_objective import main

if __name__ == "__main__":
    sys.exit(main())
