"""The one error family of satfmu: every error a command can raise for a user's input or a failing FMU.

:class:`SatfmuError` is the base; the commands print its message on one line, prefixed by the
command's name, and exit with status 2 (``satfmu.cli.main`` catches it, so no user error ends in a
traceback). Under it, one kind per concern, each also the built-in exception it used to be (so
``except ValueError`` keeps working):

============================  =================================================================
:class:`ParameterError`       a parameter set, a parameter file, a ``--set`` value, controller
                              settings, a campaign file (ValueError)
:class:`PackageError`         an SSP package, its system description, a component's connector
                              interface (ValueError)
:class:`OutputError`          an output folder or result name that cannot be used (ValueError)
:class:`FMUError`             an FMU that fails to load, instantiate or step, in our master or in
                              a third-party importer (RuntimeError)
:class:`BuildError`           building an FMU or the package: the compiler, a generator, pythonfmu
                              (RuntimeError)
:class:`AnalysisError`        the linear analysis: an operating point, a loop, a setting it cannot
                              take (ValueError)
============================  =================================================================

The modules define their own errors as subclasses of these (``satfmu.plant.ParameterError`` is the
kind itself; ``SSPError``, ``MasterError``, ``CompilerError``, ...), so a message keeps naming what
failed. This module imports nothing: every layer, the plant model included, can use it.
"""
from __future__ import annotations


class SatfmuError(Exception):
    """Base of every error satfmu raises for a user's input or a failing FMU."""


class ParameterError(SatfmuError, ValueError):
    """A parameter set, file or value that cannot be used: the message names the field and the file."""


class PackageError(SatfmuError, ValueError):
    """An SSP package, system description or component interface that cannot be used."""


class OutputError(SatfmuError, ValueError):
    """An output folder or result name that cannot be used (not writable, busy, not a plain name)."""


class FMUError(SatfmuError, RuntimeError):
    """An FMU that cannot be loaded, instantiated, initialised or stepped."""


class BuildError(SatfmuError, RuntimeError):
    """Building an FMU or the package failed (compiler, generator, packaging)."""


class AnalysisError(SatfmuError, ValueError):
    """The linear analysis cannot be done as asked (operating point, loop, settings)."""


KINDS = (ParameterError, PackageError, OutputError, FMUError, BuildError, AnalysisError)
