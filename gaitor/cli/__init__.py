"""The logic of the command-line entry points in ``scripts/`` (importable and tested here)."""
