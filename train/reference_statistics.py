"""Add the training data's value statistics to a reference model that predates them.

The code is :mod:`lidarenh.tools.reference_statistics`; this file is its command line.
"""

import sys

from lidarenh.tools.reference_statistics import main

if __name__ == "__main__":
    sys.exit(main())
