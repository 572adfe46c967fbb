"""Make a weights-only reference checkpoint from a training run's checkpoint.

The code is :mod:`lidarenh.tools.reference_checkpoint`; this file is its command line.
"""

import sys

from lidarenh.tools.reference_checkpoint import main

if __name__ == "__main__":
    sys.exit(main())
