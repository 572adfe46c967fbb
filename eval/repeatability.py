"""3 px keypoint repeatability of every detector on every image kind, per recording.

The code is :mod:`lidarenh.tools.repeatability`; this file is its command line.
"""

import sys

from lidarenh.tools.repeatability import cli_main

if __name__ == "__main__":
    sys.exit(cli_main())
