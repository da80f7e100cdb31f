"""Subcommands of the ``seamless-sim`` command line."""
