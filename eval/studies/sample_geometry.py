"""Why keypoint-sampled clouds register worse than subsamples of the same size: their geometry.

The code is :mod:`lidarenh.tools.studies.sample_geometry`; this file is its command line.
"""

import sys

from lidarenh.tools.studies.sample_geometry import main

if __name__ == "__main__":
    sys.exit(main())
