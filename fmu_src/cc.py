"""The project's one way to call the system C compiler.

Every C artefact of satfmu (the dynamics core's shared library for ctypes, the
plant FMU binaries, test and benchmark drivers) is compiled through
:func:`compile_shared` or :func:`compile_program`, so that the
flags are the same everywhere: strict C11 that must be warning-free
(``-std=c11 -Wall -Wextra -Wpedantic -Werror``), optimised and
position-independent (``-O2 -fPIC``), linked against libm.

The compiler is taken from ``$CC`` if set, else the first of ``cc``, ``gcc``,
``clang`` on ``PATH``. A missing compiler or a failed compilation raises
:class:`CompilerError` with the command line and the compiler's own output.
"""
from __future__ import annotations

import os
import shlex
import shutil
import subprocess
import sys
import tempfile
from collections.abc import Iterable, Mapping
from pathlib import Path

from ..errors import BuildError

#: flags of every satfmu C compilation
STRICT_FLAGS = ("-std=c11", "-Wall", "-Wextra", "-Wpedantic", "-Werror")
OPT_FLAGS = ("-O2", "-fPIC")
CANDIDATES = ("cc", "gcc", "clang")


class CompilerError(BuildError):
    """No C compiler was found, or a compilation failed."""


def find_compiler() -> list[str]:
    """The compiler command as an argument list: ``$CC`` (may carry flags) or cc/gcc/clang from PATH.

    Returns
    -------
    list of str
        The command and its flags.

    Raises
    ------
    CompilerError
        When ``$CC`` names no executable on PATH, or no compiler is found.
    """
    env = os.environ.get("CC")
    if env:
        cmd = shlex.split(env)
        if shutil.which(cmd[0]) is None:
            raise CompilerError(f"CC={env!r}: {cmd[0]!r} is not an executable on PATH")
        return cmd
    for name in CANDIDATES:
        path = shutil.which(name)
        if path:
            return [path]
    raise CompilerError("no C compiler found: install one (e.g. `apt-get install gcc`) "
                        f"or set CC; looked for {', '.join(CANDIDATES)} on PATH")


def _define_flags(defines: Mapping[str, str | int | None] | Iterable[str]) -> list[str]:
    if isinstance(defines, Mapping):
        return [f"-D{k}" if v is None else f"-D{k}={v}" for k, v in defines.items()]
    return [f"-D{d}" for d in defines]


def compile_shared(sources: Iterable[str | Path], output: str | Path, *,
                   include_dirs: Iterable[str | Path] = (),
                   defines: Mapping[str, str | int | None] | Iterable[str] = (),
                   extra_flags: Iterable[str] = (),
                   libraries: Iterable[str] = ("m",)) -> Path:
    """Compile C sources into one shared library and return its path.

    sources: C files, compiled and linked in one command.
    output: the library to write (parent folders are created). It is written
        under a temporary name and renamed, so a reader never sees half a file.
    include_dirs: folders for ``-I``.
    defines: ``{"NAME": value}`` (value None for a bare ``-DNAME``) or ``["NAME", "NAME=value"]``.
    extra_flags: appended after the standard flags (e.g. ``-fvisibility=hidden``, ``-g``).
    libraries: linked with ``-l`` (default: libm).

    Parameters
    ----------
    sources : iterable of str or Path
        The C files.
    output : str or Path
        The library to write.
    include_dirs : iterable of str or Path, optional
        Folders for ``-I``, keyword only.
    defines : mapping or iterable of str, optional
        Preprocessor definitions, keyword only.
    extra_flags : iterable of str, optional
        Flags after the standard ones, keyword only.
    libraries : iterable of str, optional
        Libraries for ``-l``, keyword only (default ``("m",)``).

    Returns
    -------
    Path
        The library's path.
    """
    shared = ["-dynamiclib"] if sys.platform == "darwin" else ["-shared"]
    return _compile(sources, output, shared, include_dirs, defines, extra_flags, libraries)


def compile_program(sources: Iterable[str | Path], output: str | Path, *,
                    include_dirs: Iterable[str | Path] = (),
                    defines: Mapping[str, str | int | None] | Iterable[str] = (),
                    extra_flags: Iterable[str] = (),
                    libraries: Iterable[str] = ("m",)) -> Path:
    """Compile C sources into an executable (test drivers, benchmarks); arguments as :func:`compile_shared`."""
    return _compile(sources, output, [], include_dirs, defines, extra_flags, libraries)


def _compile(sources, output, mode_flags, include_dirs, defines, extra_flags, libraries) -> Path:
    sources = [Path(s) for s in sources]
    if not sources:
        raise CompilerError("no C source files given")
    for s in sources:
        if not s.is_file():
            raise CompilerError(f"C source file {s} does not exist")
    output = Path(output)
    output.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=output.name + ".", suffix=".tmp", dir=output.parent)
    os.close(fd)
    cmd = [*find_compiler(), *STRICT_FLAGS, *OPT_FLAGS, *mode_flags,
           *(f"-I{d}" for d in include_dirs), *_define_flags(defines), *extra_flags,
           *(str(s) for s in sources), "-o", tmp, *(f"-l{lib}" for lib in libraries)]
    try:
        proc = subprocess.run(cmd, capture_output=True, text=True)
        if proc.returncode != 0:
            raise CompilerError(f"C compilation failed (exit {proc.returncode}):\n  {shlex.join(cmd)}\n"
                                f"{proc.stderr.strip() or proc.stdout.strip()}")
        os.chmod(tmp, 0o755)
        os.replace(tmp, output)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)
    return output


def needs_rebuild(output: str | Path, inputs: Iterable[str | Path]) -> bool:
    """True if ``output`` is missing or older than any of ``inputs``.

    Parameters
    ----------
    output : str or Path
        The built file.
    inputs : iterable of str or Path
        The files it is built from (they must exist).

    Returns
    -------
    bool
        Whether `output` must be built again.
    """
    output = Path(output)
    if not output.exists():
        return True
    built = output.stat().st_mtime_ns
    return any(Path(p).stat().st_mtime_ns > built for p in inputs)
