"""Subcommands of the ``icada`` command line, one module each (see :mod:`icada.cli`)."""

__all__: list[str] = []
