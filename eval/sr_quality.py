"""Per-scan quality of an SR checkpoint against bicubic and nearest upsampling.

The code is :mod:`lidarenh.tools.sr_quality`; this file is its command line.
"""

import sys

from lidarenh.tools.sr_quality import main

if __name__ == "__main__":
    sys.exit(main())
