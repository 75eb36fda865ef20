"""The public API has numpydoc docstrings; a long module says why it is one module (issue 15).

The public names are those the packages' ``__init__.py`` export (their ``__all__``, else the names
they import), and the functions and classes one module imports from another (``from M import name``
anywhere in a module of the source folders below, relative or absolute, at the top or inside a
function; not underscore names, not submodules) or uses through a module it imports under a name
(``from . import guard`` / ``import satfmu.fmu_src.fmu_generate as fg``, then ``guard.X`` / ``fg.X``).
Each callable's own docstring (a class's, not an inherited one) has

* a ``Parameters`` section naming every parameter when it takes any (a class: its ``__init__``'s,
  unless that is inherited from a built-in such as ``Exception``);
* a ``Returns`` section when it is a function whose body has a ``return <value>`` statement;
* a ``Raises`` section naming each satfmu error (``satfmu.errors.SatfmuError`` and its kinds) its
  own body raises.

A Python module over 450 lines (the folders of docs/architecture.md's "Where a change goes") says in
its module docstring why it is one module: a sentence with the words "one module".
"""
from __future__ import annotations

import ast
import importlib
import inspect
import re
import textwrap
from pathlib import Path

import pytest

from satfmu.errors import SatfmuError

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("satfmu.plant", "satfmu.controller", "satfmu.ssp", "satfmu.analysis", "satfmu.analysis.montecarlo")
#: the source folders whose modules the length rule covers
MODULE_GLOBS = ("plant/*.py", "controller/*.py", "ssp/*.py", "analysis/*.py", "analysis/montecarlo/*.py",
                "satfmu/*.py", "fmu_src/*.py", "fmu_src/*/*.py")
LONG_MODULE = 450
_HEADER = re.compile(r"^(\w[\w ]*)\n-{3,}$", re.M)


def exported_names(package: str) -> list[str]:
    """A package's ``__all__``, else the public names its ``__init__.py`` imports or defines."""
    module = importlib.import_module(package)
    if hasattr(module, "__all__"):
        return list(module.__all__)
    tree = ast.parse(Path(module.__file__).read_text())
    names = []
    for node in tree.body:
        if isinstance(node, (ast.Import, ast.ImportFrom)):
            names += [(a.asname or a.name).split(".")[0] for a in node.names]
        elif isinstance(node, (ast.FunctionDef, ast.ClassDef)):
            names.append(node.name)
    return [n for n in names if not n.startswith("_") and n != "annotations"]


def public_callables() -> list[tuple[str, object]]:
    out = []
    for package in PACKAGES:
        module = importlib.import_module(package)
        for name in exported_names(package):
            obj = getattr(module, name)
            if (inspect.isclass(obj) or inspect.isfunction(obj)) and obj.__module__.startswith("satfmu"):
                out.append((f"{package}.{name}", obj))
    return out


def sections(doc: str | None) -> dict[str, str]:
    """The numpydoc sections of a docstring: header -> body text."""
    doc = inspect.cleandoc(doc or "")
    heads = list(_HEADER.finditer(doc))
    return {m.group(1): doc[m.end():heads[i + 1].start() if i + 1 < len(heads) else len(doc)]
            for i, m in enumerate(heads)}


def documented_names(section: str) -> set[str]:
    """The names a Parameters / Raises section lists: its unindented lines, before `` : ``."""
    names = set()
    for line in section.splitlines():
        if line and not line[0].isspace():
            names.update(n.strip().lstrip("*") for n in line.split(" : ")[0].split(","))
    return names


def own_doc(obj) -> str | None:
    return obj.__doc__ if inspect.isclass(obj) else inspect.getdoc(obj)


def signature_target(obj):
    """The function whose parameters a docstring documents (a class: its ``__init__``), or None."""
    if inspect.isfunction(obj):
        return obj
    init = obj.__init__
    if init is object.__init__ or hasattr(init, "__objclass__"):      # a built-in's (Exception) __init__
        return None
    return init


def parameter_names(obj) -> list[str]:
    target = signature_target(obj)
    if target is None:
        return []
    params = list(inspect.signature(target).parameters)
    return params[1:] if inspect.isclass(obj) else params


def _body(fn) -> ast.AST:
    return ast.parse(textwrap.dedent(inspect.getsource(fn))).body[0]


def _own_nodes(fn):
    """The nodes of a function's own body (not of the functions and classes nested in it)."""
    root = _body(fn)
    todo = list(ast.iter_child_nodes(root))
    while todo:
        node = todo.pop()
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.Lambda, ast.ClassDef)):
            continue
        yield node
        todo.extend(ast.iter_child_nodes(node))


def returns_value(fn) -> bool:
    """The function's own body has ``return <value>`` (neither a bare ``return`` nor ``return None``)."""
    return any(isinstance(n, ast.Return) and n.value is not None
               and not (isinstance(n.value, ast.Constant) and n.value.value is None) for n in _own_nodes(fn))


def satfmu_errors_raised(fn) -> set[str]:
    """The satfmu error classes a function's own body raises by name (``raise X(...)`` / ``raise X``)."""
    found = set()
    for node in _own_nodes(fn):
        if isinstance(node, ast.Raise) and node.exc is not None:
            exc = node.exc.func if isinstance(node.exc, ast.Call) else node.exc
            if isinstance(exc, ast.Name):
                cls = fn.__globals__.get(exc.id)
                if inspect.isclass(cls) and issubclass(cls, SatfmuError):
                    found.add(exc.id)
    return found


def module_name(path: Path) -> str:
    """The installed name of a source file: ``plant/x.py`` -> ``satfmu.plant.x`` (a package: its folder's)."""
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    if parts[0] != "satfmu":
        parts.insert(0, "satfmu")
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def source_modules() -> dict[str, Path]:
    """Installed module name -> source file, for every Python file of :data:`MODULE_GLOBS`."""
    return {module_name(p): p for p in sorted({p for pattern in MODULE_GLOBS for p in ROOT.glob(pattern)})}


def _from_module(node: ast.ImportFrom, importer: str, is_package: bool) -> str:
    """The absolute name of the module a ``from ... import`` reads, relative levels resolved against
    ``importer`` (a package's own name when ``is_package``)."""
    if not node.level:
        return node.module or ""
    here = importer.split(".") if is_package else importer.split(".")[:-1]
    return ".".join(here[:len(here) - (node.level - 1)] + ([node.module] if node.module else []))


def _is_satfmu(module: str) -> bool:
    return module == "satfmu" or module.startswith("satfmu.")


def imported_names(tree: ast.AST, importer: str, is_package: bool) -> set[tuple[str, str]]:
    """(module, name) of every ``from module import name`` of a module's syntax tree, relative imports
    resolved against ``importer`` (a package's own name when ``is_package``); satfmu's modules only."""
    found = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            module = _from_module(node, importer, is_package)
            if _is_satfmu(module):
                found.update((module, alias.name) for alias in node.names)
    return found


def attribute_names(tree: ast.AST, importer: str, is_package: bool, modules) -> set[tuple[str, str]]:
    """(module, name) of every ``alias.name`` of a module's syntax tree where ``alias`` is a satfmu
    module of ``modules`` it imports under a name (``from P import M [as alias]``, ``import M as alias``)."""
    aliases = {}
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            package = _from_module(node, importer, is_package)
            for alias in node.names:
                if f"{package}.{alias.name}" in modules:
                    aliases[alias.asname or alias.name] = f"{package}.{alias.name}"
        elif isinstance(node, ast.Import):
            aliases.update((alias.asname, alias.name) for alias in node.names
                           if alias.asname and alias.name in modules and _is_satfmu(alias.name))
    return {(aliases[node.value.id], node.attr) for node in ast.walk(tree)
            if isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name) and node.value.id in aliases}


def cross_module_callables() -> list[tuple[str, object]]:
    """The satfmu functions and classes one source module imports from another or uses through a module
    it imports, by defining module."""
    modules = source_modules()
    out = {}
    for importer, path in modules.items():
        tree, is_package = ast.parse(path.read_text()), path.name == "__init__.py"
        for module, name in (imported_names(tree, importer, is_package)
                             | attribute_names(tree, importer, is_package, modules)):
            if name.startswith("_") or f"{module}.{name}" in modules:      # private, or a submodule
                continue
            obj = getattr(importlib.import_module(module), name)
            if ((inspect.isclass(obj) or inspect.isfunction(obj)) and obj.__module__.startswith("satfmu")
                    and obj.__module__ != importer):
                out[f"{obj.__module__}.{obj.__qualname__}"] = obj
    return sorted(out.items())


API = public_callables()
CROSS = [(name, obj) for name, obj in cross_module_callables() if all(obj is not o for _, o in API)]


def test_the_api_is_found():
    names = {name for name, _ in API}
    # one name of each package that exports any: the scan reads __all__ and the imports alike
    assert {"satfmu.plant.load_parameters", "satfmu.ssp.run_case", "satfmu.analysis.montecarlo.run_campaign",
            "satfmu.ssp.Master", "satfmu.plant.Parameters"} <= names
    assert len(API) >= 40


def test_the_cross_module_names_are_found():
    names = {name for name, _ in CROSS}
    # a relative import at the top (plant_fmu: from .channels import BasePlant), an absolute one
    # inside a function (plant_fmu.mission_plan: from satfmu.controller.ik import ...), a class
    # imported from a module of fmu_src/, a helper of satfmu/
    assert {"satfmu.analysis.channels.BasePlant", "satfmu.controller.ik.CoreKinematics",
            "satfmu.plant.parameters.read_data_file", "satfmu.ssp.results.plan_rows",
            "satfmu.fmu_src.fmu_build.CSources", "satfmu.build.ensure_built"} <= names
    # names used through an imported module: `import ... fmu_generate as fg` (fg.model_description),
    # `from . import guard` (guard.guarded), `from . import kinematics as kin` (kin.target_pose)
    assert {"satfmu.fmu_src.fmu_generate.model_description", "satfmu.fmu_src.controller_fmu.guard.guarded",
            "satfmu.plant.kinematics.target_pose", "satfmu.analysis.paper_figures.fig_control"} <= names
    # exported names are checked once, with the API; private names and submodules are not in it
    assert "satfmu.plant.parameters.load_parameters" not in names
    assert not any(name.rsplit(".", 1)[1].startswith("_") for name in names)
    assert len(CROSS) >= 150


@pytest.mark.parametrize("name, obj", API, ids=[n for n, _ in API])
def test_public_docstring_is_numpydoc(name, obj):
    check_numpydoc(name, obj)


@pytest.mark.parametrize("name, obj", CROSS, ids=[n for n, _ in CROSS])
def test_cross_module_docstring_is_numpydoc(name, obj):
    check_numpydoc(name, obj)


def check_numpydoc(name: str, obj) -> None:
    """The docstring checks of the module docstring, on one function or class."""
    doc = own_doc(obj)
    assert doc and doc.strip(), f"{name}: no docstring"
    found = sections(doc)
    params = parameter_names(obj)
    if params:
        assert "Parameters" in found, f"{name} takes {params} but its docstring has no Parameters section"
        missing = set(p for p in params) - documented_names(found["Parameters"])
        assert not missing, f"{name}: Parameters does not name {sorted(missing)}"
    if inspect.isfunction(obj) and returns_value(obj):
        assert "Returns" in found, f"{name} returns a value but its docstring has no Returns section"
    target = signature_target(obj)
    if target is not None and not target.__code__.co_filename.startswith("<"):   # not a dataclass's generated one
        raised = satfmu_errors_raised(target)
        if raised:
            assert "Raises" in found, f"{name} raises {sorted(raised)} but its docstring has no Raises section"
            assert raised <= documented_names(found["Raises"]), \
                f"{name}: Raises does not name {sorted(raised - documented_names(found['Raises']))}"


def long_modules() -> list[Path]:
    return [p for p in sorted(source_modules().values()) if len(p.read_text().splitlines()) > LONG_MODULE]


def test_long_modules_are_found():
    # the rule is not vacuous: the master (about 900 lines) is one of them
    assert ROOT / "ssp" / "master.py" in long_modules()


@pytest.mark.parametrize("path", long_modules(), ids=lambda p: str(p.relative_to(ROOT)))
def test_long_module_says_why_it_is_one(path):
    doc = ast.get_docstring(ast.parse(path.read_text())) or ""
    assert re.search(r"\bone\s+module\b", doc), \
        f"{path.relative_to(ROOT)} has over {LONG_MODULE} lines and its docstring does not say why it is one module"


# the checks themselves, on small examples: each catches the slip it is for
def _f_undocumented(a, b=1):
    """Adds.

    Parameters
    ----------
    a : int
        One.
    """
    return a + b


def _f_no_value(a):
    """Nothing back.

    Parameters
    ----------
    a : int
        One.
    """
    if a:
        return
    def inner():
        return 1
    return None


def test_the_checks_catch_their_slips():
    assert documented_names(sections(_f_undocumented.__doc__)["Parameters"]) == {"a"}   # b is missing
    assert returns_value(_f_undocumented) and not returns_value(_f_no_value)
    assert documented_names("x, y : float\n    Both.\n**kwargs\n    More.\n") == {"x", "y", "kwargs"}
    from satfmu.plant import parameters
    assert satfmu_errors_raised(parameters.load_parameters) == {"ParameterError"}
    assert parameter_names(SatfmuError) == []
    # relative imports resolve against the importer's package (a package's __init__: itself)
    tree = ast.parse("from ..errors import AnalysisError\nfrom .channels import CHANNELS\n"
                     "def f():\n    from satfmu.plant import cdynamics\nfrom numpy import pi\n")
    assert imported_names(tree, "satfmu.analysis.plant_fmu", False) == {
        ("satfmu.errors", "AnalysisError"), ("satfmu.analysis.channels", "CHANNELS"), ("satfmu.plant", "cdynamics")}
    assert imported_names(ast.parse("from .ik import DualArmIK"), "satfmu.controller", True) == {
        ("satfmu.controller.ik", "DualArmIK")}
    # names used through a module imported under a name; not through an object, not through numpy
    tree = ast.parse("import satfmu.fmu_src.fmu_generate as fg\nfrom . import kinematics as kin\n"
                     "from .. import ssp\nimport numpy as np\nfrom .model import Pose\n"
                     "def f(m):\n    return fg.format_real(kin.target_pose(m).p), np.pi, Pose.R, m.kin.x\n")
    modules = {"satfmu.fmu_src.fmu_generate", "satfmu.plant.kinematics", "satfmu.ssp", "satfmu.plant.model"}
    assert attribute_names(tree, "satfmu.plant.summary", False, modules) == {
        ("satfmu.fmu_src.fmu_generate", "format_real"), ("satfmu.plant.kinematics", "target_pose")}
    assert module_name(ROOT / "analysis" / "montecarlo" / "__init__.py") == "satfmu.analysis.montecarlo"
    assert module_name(ROOT / "satfmu" / "build.py") == "satfmu.build"
