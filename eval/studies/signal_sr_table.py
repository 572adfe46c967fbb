"""Signal x2 SR on held-out real images: lidar-trained vs camera-pretrained vs interpolation.

The code is :mod:`lidarenh.tools.studies.signal_sr_table`; this file is its command line.
"""

import sys

from lidarenh.tools.studies.signal_sr_table import main

if __name__ == "__main__":
    sys.exit(main())
