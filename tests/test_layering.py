"""The standing rules of the code's shape: the layers core (hrsf_drake/) -> systems/ -> diagrams/ ->
sims/ import only downwards, no import cycle among the modules, no module over 400 lines.

Every import counts, also one inside a function. The one exception: a package's `__main__.py`, an
entry point that nothing imports (`python -m hrsf_drake.ssm` and `python -m hrsf_drake.coverage`
keep their names while their command lines live in diagrams/).
"""

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
LAYERS = {"hrsf_drake": ROOT / "hrsf_drake", "hrsf_drake.systems": ROOT / "systems",
          "hrsf_drake.diagrams": ROOT / "diagrams"}
RANK = {"hrsf_drake": 0, "hrsf_drake.systems": 1, "hrsf_drake.diagrams": 2}
MAX_LINES = 400


def _modules() -> dict[str, Path]:
    modules = {}
    for package, folder in LAYERS.items():
        for path in folder.rglob("*.py"):
            parts = list(path.relative_to(folder).with_suffix("").parts)
            if parts[-1] == "__init__":
                parts = parts[:-1]
            modules[".".join([package, *parts])] = path
    return modules


def _layer(module: str) -> str:
    for package in ("hrsf_drake.systems", "hrsf_drake.diagrams"):
        if module == package or module.startswith(package + "."):
            return package
    return "hrsf_drake"


def _imports(modules: dict[str, Path]) -> dict[str, set[str]]:
    def resolve(name: str) -> str | None:
        while name and name not in modules:
            name = name.rpartition(".")[0]
        return name or None

    graph = {}
    for module, path in modules.items():
        deps = set()
        package = module if path.name == "__init__.py" else module.rpartition(".")[0]
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            if isinstance(node, ast.Import):
                deps |= {resolve(alias.name) for alias in node.names}
            elif isinstance(node, ast.ImportFrom):
                base = node.module or ""
                if node.level:
                    prefix = package
                    for _ in range(node.level - 1):
                        prefix = prefix.rpartition(".")[0]
                    base = f"{prefix}.{base}" if base else prefix
                for alias in node.names:
                    full = f"{base}.{alias.name}"
                    deps.add(full if full in modules else resolve(base))
        deps.discard(None)
        deps.discard(module)
        graph[module] = deps
    return graph


def _cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan, iterative)."""
    index, low, on_stack, stack, found, counter = {}, {}, set(), [], [], 0
    for root in graph:
        if root in index:
            continue
        work = [(root, iter(sorted(graph[root])))]
        index[root] = low[root] = counter
        counter += 1
        stack.append(root)
        on_stack.add(root)
        while work:
            node, children = work[-1]
            child = next(children, None)
            if child is not None:
                if child not in index:
                    index[child] = low[child] = counter
                    counter += 1
                    stack.append(child)
                    on_stack.add(child)
                    work.append((child, iter(sorted(graph[child]))))
                elif child in on_stack:
                    low[node] = min(low[node], index[child])
                continue
            work.pop()
            if work:
                low[work[-1][0]] = min(low[work[-1][0]], low[node])
            if low[node] == index[node]:
                component = []
                while True:
                    member = stack.pop()
                    on_stack.discard(member)
                    component.append(member)
                    if member == node:
                        break
                if len(component) > 1:
                    found.append(sorted(component))
    return found


def test_the_cycle_finder_finds_a_cycle():
    graph = {"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}
    assert _cycles(graph) == [["a", "b", "c"]]
    assert _cycles({"a": {"b"}, "b": set()}) == []


def test_no_import_cycle():
    graph = _imports(_modules())
    assert len(graph) > 100  # the walk found the project
    assert _cycles(graph) == []


def test_layers_import_only_downwards():
    graph = _imports(_modules())
    upwards = [f"{module} -> {dep}" for module, deps in graph.items() for dep in deps
               if RANK[_layer(dep)] > RANK[_layer(module)]
               and not module.endswith(".__main__")]
    assert upwards == []


def test_no_module_over_400_lines():
    folders = [*LAYERS.values(), ROOT / "sims"]
    long = {str(path.relative_to(ROOT)): n for folder in folders for path in folder.rglob("*.py")
            if (n := len(path.read_text().splitlines())) > MAX_LINES}
    assert long == {}
