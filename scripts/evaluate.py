"""Evaluate controllers in GaitorPallet-v0 over seeded episodes (``--help`` for the options;
:mod:`gaitor.cli.evaluate` holds the logic and the examples)."""

from gaitor.cli.evaluate import main

if __name__ == "__main__":
    main()
