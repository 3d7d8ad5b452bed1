"""optseek's version, in one place: the package, the command line and the wheel's metadata read it."""

__all__ = ["__version__"]

__version__ = "0.1.0"
