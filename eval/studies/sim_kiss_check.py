"""KISS-ICP as shipped on simulated sequences: is the ground truth usable, is the corridor hard?

The code is :mod:`lidarenh.tools.studies.sim_kiss_check`; this file is its command line.
"""

import sys

from lidarenh.tools.studies.sim_kiss_check import main

if __name__ == "__main__":
    sys.exit(main())
