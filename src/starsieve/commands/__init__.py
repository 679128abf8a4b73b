"""The CLI's commands, one module per group; :mod:`starsieve.cli` parses the arguments and dispatches."""
