"""``python -m weldopt``."""

import sys

from weldopt.cli import main

sys.exit(main())
