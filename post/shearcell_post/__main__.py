"""Entry point: ``python -m shearcell_post ...``."""

import sys

from .cli import main

if __name__ == "__main__":
    sys.exit(main())
