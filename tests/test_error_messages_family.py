"""Every error class of the family has its message checked by a test (issue 17).

A class that some module raises itself needs a test that raises it and matches its message:
``raises_one_line(<Class>, ...)`` (the helper of tests/test_error_messages_*.py, which also checks
that the message is one line), ``pytest.raises(<Class>, match=...)``, or, for an error raised in a
subprocess (libcosim), the expected line ``"<Class>: <message>"`` the subprocess prints. A class nothing raises
directly (a kind, a base) is covered by a subclass's test. bench/raise_sites.py lists the raise
sites and which of them a test checks.
"""
from __future__ import annotations

import ast
import re
from pathlib import Path

from test_errors import _error_classes

ROOT = Path(__file__).resolve().parents[1]
SOURCES = ("plant", "controller", "ssp", "analysis", "fmu_src", "satfmu")


def _raised_names() -> set[str]:
    """The class names that appear as ``raise Name(...)`` / ``raise module.Name(...)`` in the sources."""
    names = set()
    for top in SOURCES:
        for path in (ROOT / top).rglob("*.py"):
            for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
                if isinstance(node, ast.Raise) and isinstance(node.exc, ast.Call):
                    f = node.exc.func
                    names.add(f.attr if isinstance(f, ast.Attribute) else getattr(f, "id", ""))
    return names


def _message_tested(name: str, tests_text: str) -> bool:
    return bool(re.search(rf"raises_one_line\(\s*(\w+\.)*{name}\s*,", tests_text)
                or re.search(rf"pytest\.raises\(\s*(\w+\.)*{name}\s*,\s*match=", tests_text)
                or re.search(rf"[\"']{name}: ", tests_text))


def test_every_raised_error_class_has_a_message_test():
    tests_text = "\n".join(p.read_text(encoding="utf-8") for p in sorted((ROOT / "tests").glob("test_*.py")))
    raised = _raised_names()
    classes = _error_classes()
    assert {"SSPError", "LibcosimError", "GenerateError", "FmuError"} <= raised   # the walks did reach them
    missing = sorted(n for n, c in classes.items() if c.__name__ in raised and not _message_tested(c.__name__,
                                                                                                   tests_text))
    assert not missing, f"raised, but no test checks a message of: {missing}"
    # a class never raised directly: one of its subclasses is
    for name, cls in classes.items():
        if cls.__name__ not in raised:
            subs = [c for c in classes.values() if c is not cls and issubclass(c, cls) and c.__name__ in raised]
            assert subs, f"{name}: neither it nor a subclass is raised anywhere"
