"""Check the camera-pretrained CARN-M against its published behaviour on camera photos.

The code is :mod:`lidarenh.tools.studies.camera_sr_check`; this file is its command line.
"""

import sys

from lidarenh.tools.studies.camera_sr_check import main

if __name__ == "__main__":
    sys.exit(main())
