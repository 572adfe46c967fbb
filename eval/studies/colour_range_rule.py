"""How far a range-corrected signal rank alone predicts the lab2 colour target: no network.

The code is :mod:`lidarenh.tools.studies.colour_range_rule`; this file is its command line.
"""

import sys

from lidarenh.tools.studies.colour_range_rule import main

if __name__ == "__main__":
    sys.exit(main())
