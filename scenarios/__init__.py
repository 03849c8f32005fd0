"""Runnable scenes and the ``flexchain`` command line."""
from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("flexchain")
except PackageNotFoundError:  # running from a source tree that is not installed
    __version__ = "0.1.0"
