"""House rules checked on the source: no function of ppnet takes more than 8 parameters."""

import ast
from pathlib import Path

SRC = Path(__file__).resolve().parents[1] / "src" / "ppnet"
MAX_PARAMS = 8


def _params(fn: ast.FunctionDef | ast.AsyncFunctionDef) -> int:
    a = fn.args
    names = [x.arg for x in a.posonlyargs + a.args + a.kwonlyargs]
    if names and names[0] in ("self", "cls"):
        names = names[1:]
    return len(names) + (a.vararg is not None) + (a.kwarg is not None)


def test_no_function_takes_more_than_eight_parameters():
    long = [f"{f.relative_to(SRC.parent)}:{n.lineno} {n.name} ({_params(n)})"
            for f in sorted(SRC.rglob("*.py"))
            for n in ast.walk(ast.parse(f.read_text()))
            if isinstance(n, (ast.FunctionDef, ast.AsyncFunctionDef)) and _params(n) > MAX_PARAMS]
    assert not long, "functions with more than 8 parameters: " + "; ".join(long)


def test_the_counter_counts():
    fn = ast.parse("def f(self, a, b=1, *args, c, **kw): pass").body[0]
    assert _params(fn) == 5  # a, b, *args, c, **kw; self does not count
