"""The version of fxtsym (one definition; ``fxtsym.__version__`` re-exports it)."""

__version__ = "0.1.0"
