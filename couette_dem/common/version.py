"""The package's version, in the one module every room may import (the package's root holds
its Python API, which sits above every room: no room imports the root)."""

__version__ = "0.1.0"
