"""``python -m monkeybar_pin``: the ``monkeybar`` command line."""

import sys

from monkeybar_pin.cli import main

sys.exit(main())
