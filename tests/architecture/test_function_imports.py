"""Function-level imports of cosim modules: each one says why it is not at the top of its module
(start-up time, an optional heavy dependency, a worker process), in a comment on its line or on
the line above its block of consecutive imports (issue 17)."""

import ast
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]


def _is_cosim(node: ast.AST) -> bool:
    if isinstance(node, ast.ImportFrom):
        return node.level > 0 or (node.module or "").split(".")[0] == "cosim"
    if isinstance(node, ast.Import):
        return any(a.name.split(".")[0] == "cosim" for a in node.names)
    return False


def uncommented_imports(source: str) -> list[tuple[int, str]]:
    """(line, text) of each function-level import of a cosim module with no comment on its lines
    or the line just above, nor on an import statement before it in the same run of consecutive
    import statements (one comment covers the run that follows it)."""
    lines = source.splitlines()
    tree = ast.parse(source)

    def has_comment(first: int, last: int) -> bool:        # 1-based, inclusive
        return any("#" in lines[k - 1] for k in range(first, last + 1))

    def comment_line(k: int) -> bool:
        return 1 <= k <= len(lines) and lines[k - 1].strip().startswith("#")

    found = set()
    for fn in ast.walk(tree):
        if not isinstance(fn, (ast.FunctionDef, ast.AsyncFunctionDef)):
            continue
        for node in ast.walk(fn):
            for field in ("body", "orelse", "finalbody", "handlers"):
                body = getattr(node, field, None)
                if not isinstance(body, list):
                    continue
                covered = False       # the import statement just before is covered
                for stmt in body:
                    if not isinstance(stmt, (ast.Import, ast.ImportFrom)):
                        covered = False
                        continue
                    covered = (covered or has_comment(stmt.lineno, stmt.end_lineno)
                               or comment_line(stmt.lineno - 1))
                    if _is_cosim(stmt) and not covered:
                        found.add((stmt.lineno, lines[stmt.lineno - 1].strip()))
    return sorted(found)


def test_every_function_level_cosim_import_says_why():
    missing = []
    for path in sorted((REPO / "cosim").rglob("*.py")):
        for line, text in uncommented_imports(path.read_text()):
            missing.append(f"{path.relative_to(REPO)}:{line}: {text}")
    assert missing == [], "\n".join(missing)


def test_an_uncommented_import_is_found():
    """The check itself, on source strings."""
    bare = ("def f():\n"
            "    import os\n"
            "    from cosim.io import loader\n"
            "    return loader\n")
    assert uncommented_imports(bare) == [(3, "from cosim.io import loader")]
    relative = "def f():\n    x = 1\n    from .twin import run\n"
    assert uncommented_imports(relative) == [(3, "from .twin import run")]
    nested = ("def f():\n    def g():\n        if True:\n"
              "            import cosim.numerics.stepper\n")
    assert uncommented_imports(nested) == [(4, "import cosim.numerics.stepper")]
    # a comment above the block covers the block; one after a statement does not carry on
    covered = ("def f():\n"
               "    # lazy: keeps cosim --help free of numba\n"
               "    from cosim.io import loader\n"
               "    from cosim.solve.run_loop import run\n"
               "    x = 1\n"
               "    from cosim.io import results\n")
    assert uncommented_imports(covered) == [(6, "from cosim.io import results")]
    assert uncommented_imports("def f():\n    from cosim import a  # lazy: numba\n") == []
    # top-level imports and other packages are not this check's business
    assert uncommented_imports("from cosim.io import loader\ndef f():\n    import numpy\n") == []
