"""``python -m sitl``: same as the ``remus-sitl`` console script."""

import sys

from sitl.launch import main

sys.exit(main())
