"""The robustness sweep of the expert and Gaitor over speeds, friction, payloads and pushes
(``--help`` for the options; :mod:`gaitor.cli.sweep` holds the logic and the examples)."""

from gaitor.cli.sweep import main

if __name__ == "__main__":
    main()
