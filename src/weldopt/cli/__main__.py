"""``python -m weldopt.cli``."""

import sys

from weldopt.cli import main

sys.exit(main())
