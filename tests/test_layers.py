"""The package graph: no import cycle, and no arrow that runs up the layers (docs/architecture.md)."""

import ast
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
PACKAGES = ("perception", "seamless_sim", "envs", "experiments")
# perception -> nothing of ours; seamless_sim -> perception; envs -> both; the CLI and the scripts -> all.
_CLI = ("seamless_sim.cli", "seamless_sim.__main__", "seamless_sim.commands")
# Known exceptions (named in docs/architecture.md); nothing may be added here.
_KNOWN_CYCLES: list[set[str]] = []
_KNOWN_UPWARD: set[tuple[str, str]] = set()


def layer(module: str) -> int:
    if module.startswith("perception"):
        return 0
    if any(module == c or module.startswith(c + ".") for c in _CLI) or module.startswith("experiments"):
        return 3
    return 1 if module.startswith("seamless_sim") else 2


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(REPO).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _modules() -> dict[str, Path]:
    return {_module_name(p): p for pkg in PACKAGES for p in (REPO / pkg).rglob("*.py")}


def import_graph(include_type_checking: bool = False) -> dict[str, set[str]]:
    """Module -> our modules it imports (anywhere in the file, in functions too)."""
    modules = _modules()

    def resolve(name: str) -> str | None:
        while name and name not in modules:
            name = name.rpartition(".")[0]
        return name or None

    graph: dict[str, set[str]] = {}
    for mod, path in modules.items():
        out = graph.setdefault(mod, set())
        package = mod if path.name == "__init__.py" else mod.rpartition(".")[0]

        stack: list[tuple[ast.AST, bool]] = [(ast.parse(path.read_text()), False)]
        while stack:  # (node, inside an "if TYPE_CHECKING:" block)
            node, type_checking = stack.pop()
            for child in ast.iter_child_nodes(node):
                tc = type_checking or (isinstance(child, ast.If) and "TYPE_CHECKING" in ast.unparse(child.test))
                names: list[str] = []
                if isinstance(child, ast.Import):
                    names = [a.name for a in child.names]
                elif isinstance(child, ast.ImportFrom):
                    base = child.module or ""
                    if child.level:
                        up = package
                        for _ in range(child.level - 1):
                            up = up.rpartition(".")[0]
                        base = f"{up}.{base}" if base else up
                    # "from pkg import sub" imports pkg.sub; "from mod import name" imports mod.
                    names = [resolve(f"{base}.{a.name}") or base for a in child.names]
                for name in names:
                    target = resolve(name)
                    if target and target != mod and (include_type_checking or not tc):
                        out.add(target)
                stack.append((child, tc))
    return graph


def cycles(graph: dict[str, set[str]]) -> list[set[str]]:
    """Strongly connected components with more than one module (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    found: list[set[str]] = []

    def strong(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        for w in graph.get(v, ()):
            if w not in index:
                strong(w)
                low[v] = min(low[v], low[w])
            elif w in stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = set()
            while True:
                w = stack.pop()
                comp.add(w)
                if w == v:
                    break
            if len(comp) > 1:
                found.append(comp)

    for v in sorted(graph):
        if v not in index:
            strong(v)
    return found


def test_no_import_cycle():
    new = [c for c in cycles(import_graph()) if c not in _KNOWN_CYCLES]
    assert not new, f"import cycles: {new}"


def test_no_arrow_runs_up_the_layers():
    upward = {
        (a, b)
        for a, targets in import_graph(include_type_checking=True).items()
        for b in targets
        if layer(b) > layer(a) or (layer(a) == 3 and a.startswith("seamless_sim") and b.startswith("experiments"))
    }
    assert not upward - _KNOWN_UPWARD, f"imports against the layers: {sorted(upward - _KNOWN_UPWARD)}"


def test_nothing_imports_a_script_or_a_test():
    offenders = {
        (a, b) for a, targets in import_graph(True).items() for b in targets if b.startswith("experiments")
    }
    assert all(a.startswith("experiments") for a, _ in offenders), sorted(offenders)
    for path in (REPO / "tests").glob("*.py"):
        text = path.read_text()
        if path.name != Path(__file__).name:  # scripts run in conftest.run_script
            assert "spec_from_file_location" not in text and "runpy" not in text, f"{path.name} loads a script"
        for node in ast.walk(ast.parse(text)):
            if isinstance(node, (ast.Import, ast.ImportFrom)):
                mods = [a.name for a in node.names] if isinstance(node, ast.Import) else [node.module or ""]
                assert not any(m.split(".")[0] == "experiments" for m in mods), f"{path.name} imports a script"


def test_the_layer_check_sees_a_cycle_and_an_upward_arrow():
    graph = {"seamless_sim.a": {"seamless_sim.b"}, "seamless_sim.b": {"seamless_sim.a", "envs.x"}}
    assert cycles(graph) == [{"seamless_sim.a", "seamless_sim.b"}]
    assert layer("envs.x") > layer("seamless_sim.b") and layer("seamless_sim.commands.info") == 3
