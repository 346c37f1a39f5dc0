"""The package's one version number, on the ground floor so that any layer can say which version wrote a file."""

__version__ = "0.8.0"
