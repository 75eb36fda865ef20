"""satfmu.docstrings.parameters_from: the shared Parameters entries land where numpydoc expects them,
in the signature's order, and a function the table does not fit is refused when it is defined."""
from __future__ import annotations

import inspect

import pytest

from satfmu.docstrings import parameters_from

TABLE = {"a": ("int", "The first."), "b": ("str", "The second.")}


def test_a_section_before_returns_in_signature_order():
    @parameters_from(TABLE)
    def f(b, a):
        """Summary.

        Returns
        -------
        int
            Something.
        """
    assert inspect.getdoc(f) == ("Summary.\n\nParameters\n----------\nb : str\n    The second.\na : int\n"
                                 "    The first.\n\nReturns\n-------\nint\n    Something.")


def test_shared_entries_on_top_of_the_function_s_own():
    @parameters_from(TABLE)
    def f(a, c):
        """Summary.

        Parameters
        ----------
        c : float
            Its own.

        Returns
        -------
        float
            Something.
        """
    doc = inspect.getdoc(f)
    assert "Parameters\n----------\na : int\n    The first.\nc : float\n    Its own.\n\nReturns" in doc


def test_the_shared_returns_section_of_one_line_docstrings():
    @parameters_from(TABLE, returns=("Path", "The file written."))
    def f(a):
        """One line."""
    assert inspect.getdoc(f) == ("One line.\n\nParameters\n----------\na : int\n    The first.\n\n"
                                 "Returns\n-------\nPath\n    The file written.")


def _documented(fn, doc: str):
    fn.__doc__ = doc
    return fn


#: (a function, its docstring, what parameters_from says of it)
MISFITS = {
    "a shared argument after its own": (lambda c, a: None, "x\n\nReturns\n-------\nint\n    y\n", "first arguments"),
    "its own argument undescribed": (lambda a, c: None, "x\n\nReturns\n-------\nint\n    y\n", "describes none of"),
    "no Returns section to put the Parameters before": (lambda a: None, "x", "no Returns section"),
}


@pytest.mark.parametrize("fn, doc, message", MISFITS.values(), ids=MISFITS)
def test_misfits_are_refused_at_definition(fn, doc, message):
    with pytest.raises(TypeError, match=message):
        parameters_from(TABLE)(_documented(fn, doc))
