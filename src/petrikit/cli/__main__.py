"""``python -m petrikit.cli``."""

import sys

from petrikit.cli import main

sys.exit(main())
