"""Super-resolution training: ``python train/sr.py fit --config configs/trainer/default.yaml
--config configs/sr/quickstart.yaml``.

The code is :mod:`lidarenh.tools.train_sr`; this file is its command line.
"""

import sys

from lidarenh.tools.train_sr import main

if __name__ == "__main__":
    sys.exit(main())
