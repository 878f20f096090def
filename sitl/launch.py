"""``remus-sitl``'s entry point: the ahead-of-time compiled kernels first, then the CLI.

The kernels must be chosen before anything defines one (``sitl.aot.activate``), so this
module imports nothing of the simulator before it; ``python -m sitl`` runs the same.
"""

from __future__ import annotations

from sitl import aot


def main(argv: list[str] | None = None) -> int:
    """Load the compiled kernels if they match, then run ``sitl.cli.main``."""
    aot.activate()
    from sitl.cli import main as cli_main

    return cli_main(argv)
