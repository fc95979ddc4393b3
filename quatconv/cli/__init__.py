"""The command line: `quatconv convert | inspect | plot`, thin click commands over the library."""

from quatconv.cli.main import cli, main

__all__ = ["cli", "main"]
