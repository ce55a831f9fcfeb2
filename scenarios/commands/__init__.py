"""Sub-commands of the ``saferad`` command line (see scenarios.cli)."""
