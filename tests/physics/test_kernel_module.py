"""kernels.py as one module: no top-level name is bound twice.

numba freezes a global's value when it compiles a function that reads it, and the value
it sees is the module's final one: a layout constant bound again further down the file
(e.g. a second kernel's workspace row with the same name) silently changes every kernel
that reads it. This happened once when the sagittal kernel was appended."""

import ast
from pathlib import Path

from milligym.physics import kernels


def test_every_top_level_name_of_the_kernel_module_is_bound_once():
    tree = ast.parse(Path(kernels.__file__).read_text())
    seen: dict[str, int] = {}
    twice = []
    for node in tree.body:
        names = []
        if isinstance(node, ast.Assign):
            for target in node.targets:
                elts = [target] if isinstance(target, ast.Name) else getattr(target, "elts", [])
                names += [e.id for e in elts if isinstance(e, ast.Name)]
        elif isinstance(node, ast.FunctionDef | ast.AnnAssign):
            names = [node.name] if isinstance(node, ast.FunctionDef) else [node.target.id]
        for name in names:
            if name in seen:
                twice.append((name, seen[name], node.lineno))
            seen[name] = node.lineno
    assert not twice, twice
