"""Rebuild a shipped model with one command: ``python train/rebuild.py NAME``.

The code is :mod:`lidarenh.tools.rebuild`; this file is its command line.
"""

import sys

from lidarenh.tools.rebuild import main

if __name__ == "__main__":
    sys.exit(main())
