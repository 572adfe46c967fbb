"""Colorization training: ``python train/colorize.py fit --config configs/trainer/default.yaml
--config configs/colorize/quickstart.yaml``.

The code is :mod:`lidarenh.tools.train_colorize`; this file is its command line.
"""

import sys

from lidarenh.tools.train_colorize import main

if __name__ == "__main__":
    sys.exit(main())
