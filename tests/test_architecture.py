"""The dependency rule, enforced on the source (the README's "Architecture" section states it).

* Data flows one way: ``planners`` imports none of ``envs``, ``agents``, ``evaluation`` /
  ``evaluate``; ``envs`` imports neither ``agents`` nor ``evaluation`` / ``evaluate``; ``agents``
  import neither ``evaluation`` nor ``evaluate``.
* No module uses another module's underscored names: no ``from x import _name`` and no
  ``x._name`` on an imported astarlab module. A package's private *modules* (``planners/_kernels``)
  may be imported inside that package; their functions then carry public names.

The check reads every library module with :mod:`ast` (imports inside functions included); tests,
scripts and benchmarks are outside the rule.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
LAYERS = ("planners", "envs", "agents", "evaluation")
FORBIDDEN = {
    "planners": {"envs", "agents", "evaluation", "evaluate"},
    "envs": {"agents", "evaluation", "evaluate"},
    "agents": {"evaluation", "evaluate"},
    "evaluation": set(),
    "": set(),
}


def _modules():
    files = sorted(ROOT.glob("*.py"))  # the front door, evaluate.py, teleop.py, zoo.py
    for layer in LAYERS:
        if (ROOT / layer).is_dir():
            files += sorted((ROOT / layer).rglob("*.py"))
    return [f for f in files if f.exists()]


def _dotted(path: Path) -> str:
    rel = path.relative_to(ROOT).with_suffix("")
    parts = [p for p in rel.parts if p != "__init__"]
    return ".".join(["astarlab", *parts])


def _resolve(module: str, node: ast.ImportFrom) -> str:
    """The absolute module an ``ImportFrom`` names (relative imports resolved)."""
    if node.level == 0:
        return node.module or ""
    base = module.split(".")
    base = base[: len(base) - node.level]
    return ".".join(base + ([node.module] if node.module else []))


def _layer(absname: str) -> str | None:
    parts = absname.split(".")
    if parts[0] != "astarlab":
        return None
    return parts[1] if len(parts) > 1 else ""


def _imports(path: Path):
    """``(line, imported module, imported name or None, alias)`` of every import in ``path``."""
    module = _dotted(path)
    if path.name == "__init__.py":
        module += ".__init__"  # relative imports resolve against the package itself
    tree = ast.parse(path.read_text(), filename=str(path))
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for a in node.names:
                yield node.lineno, a.name, None, a.asname or a.name.split(".")[0]
        elif isinstance(node, ast.ImportFrom):
            src = _resolve(module, node)
            for a in node.names:
                yield node.lineno, src, a.name, a.asname or a.name


def test_layers_import_only_downward():
    bad = []
    for path in _modules():
        own = _layer(_dotted(path)) or ""
        own = own if own in FORBIDDEN else ""
        if path.name == "evaluate.py" and path.parent == ROOT:
            own = "evaluation"
        for line, src, name, _ in _imports(path):
            targets = {_layer(src)}
            if name is not None and _layer(src) == "":  # from astarlab import envs
                targets.add(name)
            hit = targets & FORBIDDEN[own]
            if hit:
                bad.append(f"{path.relative_to(ROOT)}:{line} imports {src}{'.' + name if name else ''}")
    assert not bad, "layer rule broken:\n" + "\n".join(bad)


def _private_uses(path: Path) -> list[str]:
    module = _dotted(path)
    out = []
    aliases = {}  # local name -> absolute astarlab module
    for line, src, name, alias in _imports(path):
        if not src.startswith("astarlab") and not src.startswith("."):
            continue
        if name is None:
            aliases[alias] = src
            continue
        target = f"{src}.{name}"
        is_module = (ROOT / Path(*target.split(".")[1:])).with_suffix(".py").exists() or (
            ROOT / Path(*target.split(".")[1:])
        ).is_dir()
        if is_module:
            aliases[alias] = target
            same_package = target.rsplit(".", 1)[0] == module.rsplit(".", 1)[0]
            if name.startswith("_") and not same_package:
                out.append(f"{path.relative_to(ROOT)}:{line} imports private module {target}")
        elif name.startswith("_") and not name.startswith("__"):
            out.append(f"{path.relative_to(ROOT)}:{line} imports {target}")
    tree = ast.parse(path.read_text())
    for node in ast.walk(tree):
        if (isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name) and node.value.id in aliases
                and node.attr.startswith("_") and not node.attr.startswith("__")):  # fmt: skip
            out.append(f"{path.relative_to(ROOT)}:{node.lineno} uses {aliases[node.value.id]}.{node.attr}")
    return out


def test_no_module_uses_another_modules_private_names():
    bad = [u for path in _modules() for u in _private_uses(path)]
    assert not bad, "private names used across modules:\n" + "\n".join(bad)


@pytest.mark.parametrize("snippet, expected", [
    ("from .search import _cell\n", "imports astarlab.planners.search._cell"),
    ("from . import search\nsearch._xy(1, 2)\n", "uses astarlab.planners.search._xy"),
    ("from astarlab.envs import scenarios as S\nS._cache\n", "uses astarlab.envs.scenarios._cache"),
])  # fmt: skip
def test_the_private_name_check_can_fail(tmp_path, monkeypatch, snippet, expected):
    probe = ROOT / "planners" / "_architecture_probe.py"
    monkeypatch.setattr(Path, "read_text", lambda self, *a, **k: snippet if self == probe else
                        Path.read_bytes(self).decode())  # fmt: skip
    assert any(expected in u for u in _private_uses(probe))


def test_the_layer_check_can_fail(monkeypatch):
    probe = ROOT / "planners" / "search.py"
    original = Path.read_text

    def fake(self, *a, **k):
        return "from astarlab.envs import scenarios\n" if self == probe else original(self, *a, **k)

    monkeypatch.setattr(Path, "read_text", fake)
    with pytest.raises(AssertionError, match="planners/search.py:1 imports astarlab.envs"):
        test_layers_import_only_downward()


# Size rule (issue 12): no file over 600 lines and no function over 60 lines. A numba kernel may be
# longer when splitting it would cost the compiled loop its inlining; its docstring then says so with
# the words "Long on purpose" and why.
MAX_FILE_LINES = 600
MAX_FUNCTION_LINES = 60
SIZE_FOLDERS = ("planners", "envs", "agents", "evaluation", "scripts", "benchmarks", "tests")


def _size_files():
    files = sorted(ROOT.glob("*.py"))  # the front door, evaluate.py, teleop.py, zoo.py
    for folder in SIZE_FOLDERS:
        if (ROOT / folder).is_dir():
            files += sorted((ROOT / folder).rglob("*.py"))
    return [f for f in files if f.exists()]


def _is_kernel(node) -> bool:
    for d in node.decorator_list:
        target = d.func if isinstance(d, ast.Call) else d
        name = target.attr if isinstance(target, ast.Attribute) else getattr(target, "id", "")
        if name in ("njit", "jit"):
            return True
    return False


def _size_offences(path: Path, text: str) -> list[str]:
    rel = path.relative_to(ROOT)
    out = []
    n = len(text.splitlines())
    if n > MAX_FILE_LINES:
        out.append(f"{rel}: {n} lines (max {MAX_FILE_LINES})")
    for node in ast.walk(ast.parse(text)):
        if not isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            continue
        length = node.end_lineno - node.lineno + 1
        if length <= MAX_FUNCTION_LINES:
            continue
        doc = ast.get_docstring(node) or ""
        if _is_kernel(node) and "Long on purpose" in doc:
            continue
        why = ", or a kernel whose docstring says 'Long on purpose' and why" if _is_kernel(node) else ""
        out.append(f"{rel}:{node.lineno} {node.name}() is {length} lines (max {MAX_FUNCTION_LINES}{why})")
    return out


def test_no_file_or_function_is_too_long():
    bad = [o for path in _size_files() for o in _size_offences(path, path.read_text())]
    assert not bad, "too long:\n" + "\n".join(bad)


def test_the_size_check_can_fail():
    body = "\n".join(f"    x{i} = {i}" for i in range(61))
    long_fn = f"def f():\n{body}\n"
    assert any("f() is 62 lines" in o for o in _size_offences(ROOT / "x.py", long_fn))
    kernel = f"@njit(cache=True)\ndef k():\n    \"\"\"Long on purpose: one loop.\"\"\"\n{body}\n"
    assert not _size_offences(ROOT / "x.py", kernel)
    assert _size_offences(ROOT / "x.py", kernel.replace("Long on purpose", "Short"))
    assert any("601 lines" in o for o in _size_offences(ROOT / "x.py", "x = 1\n" * 601))
