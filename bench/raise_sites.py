"""Which error messages the tests check: a developer's table, not part of CI (issue 17).

Every ``raise SomeError(...)`` in the Python sources of plant/, controller/, ssp/, analysis/ and
fmu_src/ is a *site*. For each the script reads, with :mod:`ast`, the class raised and the literal
parts of its message (the first argument: a string, an f-string, a concatenation, ``"..." % x`` or
``"...".format(...)``, or a local variable assigned one of these earlier in the same function), and
says whether a test under tests/ contains a piece of that message: a run of at least
:data:`MIN_RUN` characters of one literal part (the whole part when it is shorter and the message
has no longer one). The tests' text is compared as written and as its string constants (implicit
concatenation joined), with the backslashes of a regex escape (``\\(``, ``\\.``) removed.

A site whose raise statement carries the comment ``# internal`` (on any of its lines) is an
internal assertion (a C-binding size mismatch, a generator's self-check, a signal a caller catches):
it is listed but left out of the coverage. A site whose message the script cannot read is
*relayed*: it passes on a message written elsewhere (``str(exc)`` of a caught error, the C core's
message buffer, a stored text); it is listed as ``relayed`` and left out of the coverage too, since
its words are those of the site or the C function that wrote them.

    .venv/bin/python bench/raise_sites.py              # the summary per package
    .venv/bin/python bench/raise_sites.py --sites      # and one line per site
    .venv/bin/python bench/raise_sites.py --untested   # only the untested user-facing sites
    .venv/bin/python bench/raise_sites.py --tests DIR  # against another tests folder (an older revision's)
"""
from __future__ import annotations

import argparse
import ast
import re
import sys
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("plant", "controller", "ssp", "analysis", "fmu_src")
MIN_RUN = 20
"""Characters of a message's literal text a test must contain for the site to count as tested."""
INTERNAL = "# internal"


@dataclass(frozen=True)
class Site:
    """One raise statement.

    Parameters
    ----------
    package, path, line : str, str, int
        Where it is (path relative to the repository).
    cls : str
        The class raised, as written (``errors.PackageError``).
    parts : tuple of str
        The literal parts of its message, in order (empty when the message cannot be read).
    internal : bool
        The statement is marked ``# internal``.
    tested : bool
        A test contains a run of the message's literal text (see :func:`is_tested`).
    """


    package: str
    path: str
    line: int
    cls: str
    parts: tuple
    internal: bool
    tested: bool

    @property
    def status(self) -> str:
        """``internal``, ``relayed`` (no literal text to look for), ``tested`` or ``UNTESTED``."""
        if self.internal:
            return "internal"
        if not any(p.strip() for p in self.parts):
            return "relayed"
        return "tested" if self.tested else "UNTESTED"

    @property
    def start(self) -> str:
        """The message's text with ``{}`` for each formatted value, cut to 60 characters."""
        text = "{}".join(self.parts) if self.parts else "?"
        return text if len(text) <= 60 else text[:57] + "..."


def _literal_parts(node, assignments) -> list | None:
    """The literal text pieces of a message expression, or None when it is not one we can read."""
    if isinstance(node, ast.Constant) and isinstance(node.value, str):
        return [node.value]
    if isinstance(node, ast.JoinedStr):
        out = []
        for value in node.values:
            if isinstance(value, ast.Constant):
                out.append(value.value)
            else:
                out.append(None)           # a formatted value splits the literal text
        return out
    if isinstance(node, ast.BinOp) and isinstance(node.op, (ast.Add, ast.Mod)):
        left = _literal_parts(node.left, assignments)
        right = _literal_parts(node.right, assignments) if isinstance(node.op, ast.Add) else [None]
        if left is None and right is None:
            return None
        return (left or [None]) + (right or [None])
    if isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute) and node.func.attr == "format":
        return _literal_parts(node.func.value, assignments)
    if isinstance(node, ast.Name) and node.id in assignments:
        return _literal_parts(assignments[node.id], assignments)
    return None


def _pieces(parts) -> tuple:
    """Join adjacent literal pieces; a formatted value (None) separates them."""
    out, current = [], ""
    for part in parts:
        if part is None:
            out.append(current)
            current = ""
        else:
            current += part
    out.append(current)
    return tuple(out)


def _class_name(node) -> str | None:
    if isinstance(node, ast.Name):
        return node.id
    if isinstance(node, ast.Attribute):
        base = _class_name(node.value)
        return f"{base}.{node.attr}" if base else node.attr
    return None


class _Finder(ast.NodeVisitor):
    """Collects (line, end line, class, literal parts) of every ``raise Class(...)``."""

    def __init__(self):
        self.found = []
        self._scopes = [{}]

    def visit_FunctionDef(self, node):
        self._scopes.append({})
        self.generic_visit(node)
        self._scopes.pop()

    visit_AsyncFunctionDef = visit_FunctionDef

    def visit_Assign(self, node):
        for target in node.targets:
            if isinstance(target, ast.Name):
                self._scopes[-1][target.id] = node.value
        self.generic_visit(node)

    def visit_Raise(self, node):
        exc = node.exc
        if isinstance(exc, ast.Call):
            cls = _class_name(exc.func)
            if cls and cls.rsplit(".", 1)[-1][:1].isupper():
                parts = _literal_parts(exc.args[0], self._scopes[-1]) if exc.args else None
                self.found.append((node.lineno, node.end_lineno, cls, _pieces(parts) if parts else ()))
        self.generic_visit(node)


def _unescape(text: str) -> str:
    return re.sub(r"\\(?=[^\w\s])", "", text)


def test_corpus(tests_dir: Path) -> str:
    """The text of every Python file under tests/, as written and as its joined string constants.

    Parameters
    ----------
    tests_dir : Path
        The tests folder.

    Returns
    -------
    str
        One string to search, regex escapes of punctuation removed.
    """
    chunks = []
    for path in sorted(tests_dir.rglob("*.py")):
        source = path.read_text(encoding="utf-8")
        chunks.append(source)
        try:
            tree = ast.parse(source)
        except SyntaxError:
            continue
        chunks.extend(n.value for n in ast.walk(tree) if isinstance(n, ast.Constant) and isinstance(n.value, str))
    return _unescape("\n".join(chunks))


_EDGES = " \t\n:;,.()'\"="
"""Stripped from a literal piece's ends before matching: the punctuation next to a formatted value."""


def is_tested(pieces: tuple, corpus: str, min_run: int = MIN_RUN) -> bool:
    """Whether the corpus holds a run of ``min_run`` characters of one literal piece of a message.

    Parameters
    ----------
    pieces : tuple of str
        The message's literal pieces (between formatted values).
    corpus : str
        The tests' text (:func:`test_corpus`).
    min_run : int
        The shortest run that counts; a message whose longest piece is shorter counts when the
        corpus holds that whole piece (stripped of spaces and the punctuation next to a formatted
        value), if it has at least 8 characters.

    Returns
    -------
    bool
    """
    texts = [p.strip(_EDGES) for p in pieces if p and p.strip(_EDGES)]
    if not texts:
        return False
    longest = max(len(t) for t in texts)
    run = min(min_run, longest)
    if run < 8:
        return False
    for text in texts:
        for i in range(len(text) - run + 1):
            if text[i:i + run] in corpus:
                return True
    return False


def raise_sites(root: Path = ROOT, packages=PACKAGES, tests: Path | None = None) -> list:
    """Every raise site of the packages' Python sources, with whether a test checks its message.

    Parameters
    ----------
    root : Path
        The repository.
    packages : sequence of str
        Top-level folders to scan.
    tests : Path or None
        The tests folder to search (default ``root / "tests"``).

    Returns
    -------
    list of Site
    """
    corpus = test_corpus(tests or root / "tests")
    sites = []
    for package in packages:
        for path in sorted((root / package).rglob("*.py")):
            source = path.read_text(encoding="utf-8")
            lines = source.splitlines()
            finder = _Finder()
            finder.visit(ast.parse(source, filename=str(path)))
            for line, end, cls, pieces in finder.found:
                internal = any(INTERNAL in lines[i - 1] for i in range(line, end + 1))
                sites.append(Site(package, str(path.relative_to(root)), line, cls, pieces, internal,
                                  is_tested(pieces, corpus)))
    return sites


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(
        description="List every raise site of plant/, controller/, ssp/, analysis/, fmu_src/ and whether "
                    "a test under tests/ contains its message; print the coverage per package.")
    parser.add_argument("--sites", action="store_true", help="one line per site: status, class, file:line, message")
    parser.add_argument("--untested", action="store_true", help="one line per untested user-facing site only")
    parser.add_argument("--tests", type=Path, default=None, metavar="DIR",
                        help="search the tests in DIR instead of tests/ (e.g. an older revision's, "
                             "exported with `git archive REV tests | tar -x -C DIR`, then DIR/tests)")
    args = parser.parse_args(argv)
    if args.tests is not None and not args.tests.is_dir():
        parser.error(f"--tests {args.tests}: not a directory")
    sites = raise_sites(tests=args.tests)
    if args.sites or args.untested:
        for s in sites:
            if args.untested and s.status != "UNTESTED":
                continue
            print(f"{s.status:9s} {s.cls:28s} {s.path}:{s.line}  {s.start!r}")
        print()
    print(f"{'package':12s} {'tested':>7s} {'user-facing':>12s} {'coverage':>9s} {'internal':>9s} {'relayed':>8s} "
          f"{'all sites':>10s}")
    for package in PACKAGES + ("all",):
        group = sites if package == "all" else [s for s in sites if s.package == package]
        count = {k: sum(s.status == k for s in group) for k in ("tested", "UNTESTED", "internal", "relayed")}
        user = count["tested"] + count["UNTESTED"]
        share = f"{100 * count['tested'] / user:.0f} %" if user else "-"
        print(f"{package:12s} {count['tested']:7d} {user:12d} {share:>9s} {count['internal']:9d} "
              f"{count['relayed']:8d} {len(group):10d}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
