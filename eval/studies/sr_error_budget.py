"""Where an SR checkpoint's squared error lies, and what a perfect choice among the window's
low-resolution depths would leave.

The code is :mod:`lidarenh.tools.studies.sr_error_budget`; this file is its command line.
"""

import sys

from lidarenh.tools.studies.sr_error_budget import main

if __name__ == "__main__":
    sys.exit(main())
