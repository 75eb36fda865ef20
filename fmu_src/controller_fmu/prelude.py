"""The first lines of both controller FMUs' slave modules: hold Ctrl-C while the FMU loads.

The builder (build.py, :data:`~satfmu.fmu_src.controller_fmu.build.PRELUDE`) writes this file's text
at the top of the slave module ``<name>.py`` it puts in the FMU's resources, before the lines of
``fmi2_slave.py`` / ``fmi3_slave.py``: an import of a module of its own would run only after the
finder had looked for it and the interpreter had compiled it, the slave's first lines run at once.
Imported from the source tree (``__package__`` set) it does nothing.
"""
import importlib
import os

if not __package__:
    # Inside the FMU: hold Ctrl-C from the first line on, while the FMU's modules load (guard.py,
    # "Interrupts"; pythonfmu3 crashes its host when this module fails to import). Until the guard
    # is imported a stopgap handler only records the signals; the guard replaces it in one step.
    import _signal
    _host, _held = _signal.getsignal(2), []
    _stopgap = callable(_host) and not hasattr(_host, "satfmu_fmu_registry")
    if _stopgap:
        try:
            _signal.signal(2, lambda signum, frame: _held.append(signum))    # records, never raises
        except ValueError:       # not the main thread: signals are not handled in this thread anyway
            _stopgap = False
    try:
        importlib.import_module(f"{__name__}_pkg.fmu_src.controller_fmu.guard").hold_interrupts_in(
            os.path.dirname(os.path.abspath(__file__)), __name__, _host if _stopgap else None, _held)
    except BaseException:
        if _stopgap:             # never leave the stopgap behind
            import _thread
            _signal.signal(2, _host)
            for _signum in _held:
                _thread.interrupt_main(_signum)
        raise
