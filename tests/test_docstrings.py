"""The public API's docstrings: every name of ``pinbiped.__all__`` has one, and its examples run."""

from __future__ import annotations

import doctest
import inspect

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
