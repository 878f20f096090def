"""``python -m ground``: the remus-ground CLI."""

import sys

from ground.cli import main

sys.exit(main())
