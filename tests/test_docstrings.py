"""The public API's docstrings: every name of ``pinbiped.__all__`` has one, and its examples run."""

from __future__ import annotations

import ast
import doctest
import importlib
import inspect
import pkgutil

import pytest

import pinbiped


@pytest.mark.parametrize("name", pinbiped.__all__)
def test_every_public_name_has_a_docstring(name: str) -> None:
    assert (inspect.getdoc(getattr(pinbiped, name)) or "").strip(), name


@pytest.mark.parametrize("name", pinbiped.__all__)
def test_the_docstring_examples_hold(name: str) -> None:
    obj = getattr(pinbiped, name)
    finder = doctest.DocTestFinder(recurse=False)
    runner = doctest.DocTestRunner(optionflags=doctest.ELLIPSIS)
    for test in finder.find(obj, name, globs={}):
        runner.run(test)
    assert runner.failures == 0, f"{runner.failures} of {runner.tries} examples of {name} failed"


def test_the_main_names_have_examples() -> None:
    """The names a script starts from show how (the API reference's examples)."""
    finder = doctest.DocTestFinder(recurse=False)
    names = ("Biped", "Gait", "GaitOptions", "GaitProblem", "LegTable", "solve", "solve_problem")
    without = [
        n
        for n in names
        if not any(t.examples for t in finder.find(getattr(pinbiped, n), n, globs={}))
    ]
    assert not without


MODULES = sorted(m.name for m in pkgutil.iter_modules(pinbiped.__path__) if m.name[0] != "_")


@pytest.mark.parametrize("module", MODULES)
def test_every_name_a_module_exports_is_documented(module: str) -> None:
    """What the API reference shows: a docstring for each function, class and public
    method, and a ``#:`` comment (or a docstring below) for each constant."""
    mod = importlib.import_module(f"pinbiped.{module}")
    assert (mod.__doc__ or "").strip()
    source = inspect.getsource(mod)
    lines, body = source.splitlines(), ast.parse(source).body
    documented_data = set()
    for k, node in enumerate(body):
        if isinstance(node, ast.Assign | ast.AnnAssign):
            targets = node.targets if isinstance(node, ast.Assign) else [node.target]
            follows = body[k + 1] if k + 1 < len(body) else None
            string_after = (
                isinstance(follows, ast.Expr)
                and isinstance(follows.value, ast.Constant)
                and isinstance(follows.value.value, str)
            )
            if lines[node.lineno - 2].startswith("#:") or string_after:
                documented_data |= {t.id for t in targets if isinstance(t, ast.Name)}
    missing = []
    for name in getattr(mod, "__all__", []):
        obj = getattr(mod, name)
        if inspect.isclass(obj) or callable(obj):
            if not (inspect.getdoc(obj) or "").strip():
                missing.append(name)
            members = vars(obj).items() if inspect.isclass(obj) else ()
            missing += [
                f"{name}.{k}"
                for k, v in members
                if not k.startswith("_")
                and (callable(v) or isinstance(v, property | classmethod | staticmethod))
                and not (inspect.getdoc(getattr(obj, k)) or "").strip()
            ]
        elif name not in documented_data:
            missing.append(name)
    assert not missing, f"pinbiped.{module}: {missing}"
