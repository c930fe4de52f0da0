"""The version of psph (one place: the package, the output files and ``--version`` read it)."""

__version__ = "0.1.0"
