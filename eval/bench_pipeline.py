"""Time per frame of each stage of the keypoint pipeline against KISS-ICP on all points / voxels.

The code is :mod:`lidarenh.tools.bench_pipeline`; this file is its command line.
"""

import sys

from lidarenh.tools.bench_pipeline import main

if __name__ == "__main__":
    sys.exit(main())
