"""``python -m granstress.cli``."""

import sys

from granstress.cli import main

sys.exit(main())
