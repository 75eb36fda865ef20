"""The BaseController FMU: the variable table, the FMU runtime, the pythonfmu/pythonfmu3 classes and their build.

``fmi2_slave.py`` and ``fmi3_slave.py``, after the lines of ``prelude.py``, are written into each FMU
as a top-level module with a unique name (``satfmu_base_controller_fmi2_<hash>``) beside a
package of the same name plus ``_pkg`` that bundles ``plant/``, ``controller/``,
this folder's runtime and the C core's shared library (see ``build.py``). Inside the FMU the slave
module imports that package's modules; imported from the source tree it uses this package.
"""
