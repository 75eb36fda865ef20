"""The check the tests/test_error_messages_*.py files share (issue 17); no tests of its own."""
from __future__ import annotations

import re

import pytest


def raises_one_line(cls, text: str, call, *args, **kwargs) -> str:
    """Call ``call(*args, **kwargs)`` and expect a one-line message with ``text`` in it.

    Parameters
    ----------
    cls : type
        The error class expected (a subclass passes too).
    text : str
        Words the message must hold, taken literally (regex-escaped for ``pytest.raises(match=...)``).
    call : callable
        What to call, with ``args`` and ``kwargs``.

    Returns
    -------
    str
        The message.

    Raises
    ------
    AssertionError
        Nothing raised, another class, a message without ``text``, or a message of several lines
        (a command prints the message after its name, on one line).
    """
    with pytest.raises(cls, match=re.escape(text)) as info:
        call(*args, **kwargs)
    message = str(info.value)
    assert "\n" not in message, message
    return message
