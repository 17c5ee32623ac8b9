"""``python -m stylekit``: the ``stylekit`` command (:func:`stylekit.cli.main`)."""
import sys

from stylekit.cli import main

if __name__ == "__main__":  # imported (by a test walking every module), it does nothing
    sys.exit(main())
