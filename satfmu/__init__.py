"""satfmu: FMI co-simulation of space-robot base stabilisation during target transposition."""
from importlib.metadata import PackageNotFoundError, version as _version

try:
    __version__ = _version("satfmu")       # one source: pyproject.toml's version
except PackageNotFoundError:              # the sources without an installation
    __version__ = "unknown"
