import sys

from lidarenh.cli import main

sys.exit(main())
