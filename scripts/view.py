"""Watch a controller walk GaitorPallet-v0 live (``--help`` for the options;
:mod:`gaitor.cli.view` holds the logic and the examples)."""

import sys

from gaitor.cli.view import main

if __name__ == "__main__":
    sys.exit(main())
