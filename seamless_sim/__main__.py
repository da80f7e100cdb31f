"""``python -m seamless_sim``: the ``seamless-sim`` command line."""

import sys

from seamless_sim.cli import main

sys.exit(main())
