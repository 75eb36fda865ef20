"""The command line the bench scripts share: ``--build-dir`` and the FMUs built there first.

    from bench_cli import bench_parser, build_fmus
"""
from __future__ import annotations

import argparse
from pathlib import Path


def bench_parser(doc: str) -> argparse.ArgumentParser:
    """A bench script's parser: its docstring's first line as the description, and ``--build-dir``.

    Parameters
    ----------
    doc : str
        The script's docstring.

    Returns
    -------
    argparse.ArgumentParser
        The parser; the script adds its own options.
    """
    ap = argparse.ArgumentParser(description=doc.splitlines()[0])
    ap.add_argument("--build-dir", type=Path, default=Path("build"))
    return ap


def build_fmus(build, build_dir: Path) -> None:
    """Build the FMUs a script times (``build``: an FMU builder's ``build(build_dir)``), saying which were
    built and which were up to date.

    Parameters
    ----------
    build : callable
        ``build(build_dir) -> [(path, rebuilt), ...]``, as the FMU builders' ``build``.
    build_dir : Path
        The build folder.
    """
    for path, rebuilt in build(build_dir):
        print(f"{'built' if rebuilt else 'up to date'}: {path}")


def bench_arguments(doc: str, build, *options: tuple[str, dict]):
    """:func:`bench_parser` with ``options`` added, the command line parsed, then :func:`build_fmus`.

    Parameters
    ----------
    doc : str
        The script's docstring.
    build : callable
        The FMU builder's ``build`` (see :func:`build_fmus`).
    *options : (str, dict)
        The script's own options: (flag, ``add_argument`` keywords) each.

    Returns
    -------
    argparse.Namespace
        The parsed arguments (``build_dir`` and the script's).
    """
    ap = bench_parser(doc)
    for flag, keywords in options:
        ap.add_argument(flag, **keywords)
    args = ap.parse_args()
    build_fmus(build, args.build_dir)
    return args
