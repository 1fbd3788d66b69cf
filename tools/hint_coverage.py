"""Type-hint coverage of the public API (issue 13).

Public: top-level functions and methods of top-level classes whose names do not start with
``_``, plus ``__init__``. Hinted: every parameter (but a method's ``self``/``cls``) and the
return annotated. Usage: ``python tools/hint_coverage.py [-v] [paths...]``.
"""

import ast
from pathlib import Path
import sys

ROOT = Path(__file__).resolve().parents[1]
DEFAULT = [*sorted(ROOT.glob('ros_ws/src/pendulum_*/pendulum_*/**/*.py')),
           *sorted(ROOT.glob('scripts/*.py'))]


def _hinted(fn: ast.FunctionDef | ast.AsyncFunctionDef, method: bool) -> bool:
    a = fn.args
    params = [*a.posonlyargs, *a.args, *a.kwonlyargs]
    static = any(isinstance(d, ast.Name) and d.id == 'staticmethod' for d in fn.decorator_list)
    if method and not static and params:
        params = params[1:]
    params += [p for p in (a.vararg, a.kwarg) if p is not None]
    return fn.returns is not None and all(p.annotation is not None for p in params)


def public_functions(path: Path) -> list[tuple[str, bool]]:
    """``(qualified name, hinted)`` of every public function and method of ``path``."""
    tree = ast.parse(path.read_text(), str(path))
    out = []
    defs = (ast.FunctionDef, ast.AsyncFunctionDef)
    for node in tree.body:
        if isinstance(node, defs) and not node.name.startswith('_'):
            out.append((node.name, _hinted(node, False)))
        elif isinstance(node, ast.ClassDef) and not node.name.startswith('_'):
            for item in node.body:
                if isinstance(item, defs) and (item.name == '__init__'
                                               or not item.name.startswith('_')):
                    out.append((f'{node.name}.{item.name}', _hinted(item, True)))
    return out


def main(argv: list[str]) -> int:
    verbose = '-v' in argv
    paths = [Path(p) for p in argv if p != '-v'] or DEFAULT
    total = hinted = 0
    for path in paths:
        for name, ok in public_functions(path):
            total += 1
            hinted += ok
            if verbose and not ok:
                print(f'{path.relative_to(ROOT) if path.is_absolute() else path}: {name}')
    print(f'{hinted}/{total} public functions hinted ({100 * hinted / max(total, 1):.1f}%)')
    return 0


if __name__ == '__main__':
    sys.exit(main(sys.argv[1:]))
