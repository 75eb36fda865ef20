"""Numpydoc Parameters sections written once for the functions that share their arguments.

A module whose functions take the same arguments (the pose functions' ``model, r_base, R_base, q``,
the figures' ``result, path, title``) describes each argument once in a table, name -> (type,
description), and decorates the functions with ``parameters_from(TABLE)``: each gets the
Parameters section of the arguments it takes, in its signature's order, before its Returns
section, so that ``help()`` and the API documentation read as if it were written out. A function
whose first arguments are shared and the rest its own documents the rest in its own Parameters
section; the shared entries are written at its top.
"""
from __future__ import annotations

import inspect
import re
from collections.abc import Callable, Mapping

_RETURNS = re.compile(r"^([ \t]*)Returns$", re.M)
_PARAMETERS = re.compile(r"^([ \t]*)Parameters\n[ \t]*-+\n", re.M)


def _indent(doc: str) -> str:
    """The indentation of a docstring's body (its lines after the first), "" for a one-line one."""
    body = [line for line in doc.splitlines()[1:] if line.strip()]
    return min((line[:len(line) - len(line.lstrip())] for line in body), key=len, default="")


def _section(indent: str, header: str, entries: list[tuple[str | None, str, str]]) -> str:
    """A numpydoc section: the header, its underline, an entry per (name or None, type, description)."""
    lines = [f"{indent}{header}", f"{indent}{'-' * len(header)}"]
    for name, kind, text in entries:
        lines += [f"{indent}{kind if name is None else f'{name} : {kind}'}", f"{indent}    {text}"]
    return "\n".join(lines) + "\n"


def parameters_from(table: Mapping[str, tuple[str, str]], returns: tuple[str, str] | None = None) -> Callable:
    """A decorator giving a function the Parameters section of its arguments from ``table``.

    Parameters
    ----------
    table : Mapping of str to (str, str)
        Argument name -> (its numpydoc type, its description).
    returns : (str, str), optional
        The (type, description) of what every decorated function returns: its Returns section is
        written too, at the end of the docstring. None (default): each docstring has its own, and the
        Parameters section goes before it.

    Returns
    -------
    callable
        The decorator (see its docstring).
    """
    def decorate(fn: Callable) -> Callable:
        """Complete ``fn``'s docstring with the Parameters section of its arguments (and the Returns one).

        Parameters
        ----------
        fn : callable
            A function whose first arguments the table describes; its docstring has a Returns section
            unless the decorator writes it, and a Parameters section of its other arguments when it
            takes any.

        Returns
        -------
        callable
            ``fn``, its docstring completed (left alone when docstrings are stripped, ``python -OO``).
        """
        names = list(inspect.signature(fn).parameters)
        shared = [n for n in names if n in table]
        if shared != names[:len(shared)] or not shared:
            raise TypeError(f"parameters_from: {fn.__qualname__}'s first arguments are not the table's")
        if not fn.__doc__:
            return fn
        indent = _indent(fn.__doc__)
        params = _section(indent, "Parameters", [(n, *table[n]) for n in shared])
        own = _PARAMETERS.search(fn.__doc__)
        if own is not None:        # the shared entries at the top of the function's own section
            fn.__doc__ = fn.__doc__[:own.start()] + params + fn.__doc__[own.end():]
        elif shared != names:
            raise TypeError(f"parameters_from: the docstring of {fn.__qualname__} describes none of {names[len(shared):]}")
        if returns is not None:
            body = fn.__doc__.rstrip() + ("\n\n" if own is not None else f"\n\n{params}\n")
            fn.__doc__ = f"{body}{_section(indent, 'Returns', [(None, *returns)])}{indent}"
        elif own is None:
            fn.__doc__, count = _RETURNS.subn(lambda m: f"{params}\n{m.group(0)}", fn.__doc__, count=1)
            if not count:
                raise TypeError(f"parameters_from: the docstring of {fn.__qualname__} has no Returns section")
        return fn
    return decorate
