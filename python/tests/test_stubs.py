"""The type stubs say what the functions take: every function of `crownshape/__init__.pyi` and
`crownshape/_crownshape.pyi` has the real function's parameters, in order, of the same kind
(positional, keyword-only) and with the same defaults (an overload's `...` stands for any)."""

import ast
import inspect
from pathlib import Path

import pytest

import crownshape
from crownshape import _crownshape

PACKAGE = Path(crownshape.__file__).parent


def stub_functions(stub: Path):
    """(name, [(parameter, kind, default source or None)]) of each top-level function."""
    tree = ast.parse(stub.read_text())
    for node in tree.body:
        if not isinstance(node, ast.FunctionDef):
            continue
        a = node.args
        positional = a.posonlyargs + a.args
        params = []
        pos_defaults = [None] * (len(positional) - len(a.defaults)) + list(a.defaults)
        for arg, default in zip(positional, pos_defaults):
            params.append((arg.arg, "positional", default))
        for arg, default in zip(a.kwonlyargs, a.kw_defaults):
            params.append((arg.arg, "keyword", default))
        yield node.name, params


def real_parameters(function):
    out = []
    for p in inspect.signature(function).parameters.values():
        kind = "keyword" if p.kind is p.KEYWORD_ONLY else "positional"
        out.append((p.name, kind, p.default))
    return out


@pytest.mark.parametrize(
    "stub, module", [(PACKAGE / "__init__.pyi", crownshape), (PACKAGE / "_crownshape.pyi", _crownshape)]
)
def test_every_stubbed_function_has_the_real_parameters(stub, module):
    checked = set()
    for name, params in stub_functions(stub):
        real = real_parameters(getattr(module, name))
        assert [(n, k) for n, k, _ in params] == [(n, k) for n, k, _ in real], name
        for (param, _, default), (_, _, actual) in zip(params, real):
            if default is None:
                assert actual is inspect.Parameter.empty, (name, param, actual)
            elif not (isinstance(default, ast.Constant) and default.value is Ellipsis):
                assert ast.literal_eval(default) == actual, (name, param, actual)
        checked.add(name)
    public = {"reconstruct", "forest", "read_points", "read_cloud", "backends"}
    native = {"reconstruct", "forest", "read_cloud", "backends"}
    assert checked >= (public if module is crownshape else native), checked
