"""``python -m ionoheal``: the command line."""

import sys

from ionoheal.cli import main

sys.exit(main())
