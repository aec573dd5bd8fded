"""``python -m granstress.cli``."""

import sys

from . import main

sys.exit(main())
