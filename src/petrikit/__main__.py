"""``python -m petrikit``: the same as the ``petrikit`` command."""

import sys

from petrikit.cli import main

sys.exit(main())
