"""``python -m granstress``."""

import sys

from granstress.cli import main

sys.exit(main())
