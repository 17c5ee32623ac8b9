"""``python -m stylekit.cli``: the ``stylekit`` command."""
import sys

from stylekit.cli import main

if __name__ == "__main__":  # imported (by a test walking every module), it does nothing
    sys.exit(main())
