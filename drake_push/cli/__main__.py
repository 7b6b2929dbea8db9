"""``python -m drake_push.cli``."""

import sys

from drake_push.cli import main

sys.exit(main())
