"""How well unorganized clouds become lidar images: per scan rows, points kept and ring purity.

The code is :mod:`lidarenh.tools.projection_quality`; this file is its command line.
"""

import sys

from lidarenh.tools.projection_quality import main

if __name__ == "__main__":
    sys.exit(main())
