"""The add-on's shape, read from its source (no bpy needed): no import cycles (imports inside
functions count, so none can hide a cycle), no node socket looked up by display name, and no
branch on a wave model's name outside the model registry."""

import ast
import pathlib

import ocean_gerstner
from ocean_gerstner.core import models

PACKAGE = pathlib.Path(ocean_gerstner.__file__).parent
SOURCES = sorted(PACKAGE.rglob("*.py"))


def _module_name(path):
    parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


MODULES = {_module_name(p): p for p in SOURCES}


def _is_package(name):
    return MODULES[name].name == "__init__.py"


def _imports(name, tree):
    """Modules of this package that module `name` imports, anywhere in its body."""
    package = name if _is_package(name) else name.rpartition(".")[0]
    out = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out |= {a.name for a in node.names if a.name in MODULES}
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = ".".join(base[: len(base) - node.level + 1])
                target = f"{base}.{node.module}" if node.module else base
            else:
                target = node.module
            subs = {f"{target}.{a.name}" for a in node.names} & set(MODULES)
            # `from pkg import module` imports the module; `from pkg import name`, the package.
            out |= subs or ({target} & set(MODULES))
    out.discard(name)
    return out


def _graph():
    return {
        name: _imports(name, ast.parse(path.read_text(), str(path)))
        for name, path in MODULES.items()
    }


def test_the_graph_sees_the_imports_it_should():
    graph = _graph()
    assert "ocean_gerstner.core.models" in graph["ocean_gerstner.blender.properties"]
    assert "ocean_gerstner.translate" in graph["ocean_gerstner.blender.updater"]
    assert "ocean_gerstner.blender" in graph["ocean_gerstner"]  # imported inside register()


def test_no_import_cycles_anywhere_in_the_package():
    graph = _graph()
    state, stack, cycles = {}, [], []

    def visit(node):
        state[node] = "open"
        stack.append(node)
        for nxt in sorted(graph[node]):
            if state.get(nxt) == "open":
                cycles.append(stack[stack.index(nxt) :] + [nxt])
            elif nxt not in state:
                visit(nxt)
        stack.pop()
        state[node] = "done"

    for name in sorted(graph):
        if name not in state:
            visit(name)
    print(f"{len(graph)} modules, {sum(map(len, graph.values()))} imports, no cycle")
    assert not cycles, " ; ".join(" -> ".join(c) for c in cycles)


def test_the_core_never_imports_the_blender_glue_or_the_translation():
    for name, deps in _graph().items():
        if name.startswith("ocean_gerstner.core"):
            assert all(d.startswith("ocean_gerstner.core") for d in deps), (name, deps)


def test_no_node_socket_is_looked_up_by_name():
    """`node.inputs["Factor"]` breaks where Blender renames a socket (5.0 renamed "Fac");
    sockets go through blender/nodes.py, by identifier. Positional [0] lookups are fine."""
    bad = []
    for path in SOURCES:
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            if (
                isinstance(node, ast.Subscript)
                and isinstance(node.value, ast.Attribute)
                and node.value.attr in ("inputs", "outputs")
                and not (isinstance(node.slice, ast.Constant) and isinstance(node.slice.value, int))
            ):
                bad.append(f"{path.name}:{node.lineno} {ast.unparse(node)}")
            if (
                isinstance(node, ast.Call)
                and isinstance(node.func, ast.Attribute)
                and node.func.attr == "get"
                and isinstance(node.func.value, ast.Attribute)
                and node.func.value.attr in ("inputs", "outputs")
            ):
                bad.append(f"{path.name}:{node.lineno} {ast.unparse(node)}")
    assert not bad, bad


def test_no_branch_on_a_model_name_outside_the_registry():
    names = set(models.names())
    bad = []
    for path in SOURCES:
        if path == PACKAGE / "core" / "models.py":
            continue
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            if isinstance(node, ast.Compare):
                operands = [node.left, *node.comparators]
                literals = {o.value for o in operands if isinstance(o, ast.Constant)}
                for o in operands:
                    if isinstance(o, ast.Tuple | ast.Set | ast.List):
                        literals |= {e.value for e in o.elts if isinstance(e, ast.Constant)}
                if literals & names:
                    bad.append(f"{path.name}:{node.lineno} {ast.unparse(node)}")
    assert not bad, bad
