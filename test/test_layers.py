"""The import layers of the tree, read from the source (ast): no cycles, no private names
borrowed across modules, ROS only where it belongs, the product apart from the repo's tools."""

import ast
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parent.parent
TREES = ("chatter_monitor", "msg_adapters", "bench", "validation", "tools")
PRODUCT = ("chatter_monitor", "msg_adapters")
ROS_TOPS = ("rclpy", "rosidl_runtime_py", "builtin_interfaces", "rcl_interfaces",
            "ament_index_python")
"""ROS's own Python packages (and every ``*_msgs``/``*_srvs``); rosbags and mcap are not ROS."""


def module_name(path):
    parts = list(path.relative_to(REPO).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


MODULES = {module_name(p): p for tree in TREES for p in sorted((REPO / tree).rglob("*.py"))}


def is_private(name):
    return name.startswith("_") and not name.startswith("__")


def is_ros(module):
    top = module.split(".")[0]
    return top in ROS_TOPS or top.endswith(("_msgs", "_srvs"))


def imports(module):
    """(imported module, name or None, at module level, line) for every import of ``module``."""
    tree = ast.parse(MODULES[module].read_text())
    top = set(map(id, tree.body))
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out += [(a.name, None, id(node) in top, node.lineno) for a in node.names]
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            out += [(node.module, a.name, id(node) in top, node.lineno) for a in node.names]
    return out


def target(module, name):
    """The tree module an import reaches (``from pkg import mod`` reaches ``pkg.mod``)."""
    return f"{module}.{name}" if name and f"{module}.{name}" in MODULES else module


def import_graph():
    return {m: {target(mod, name) for mod, name, _, _ in imports(m)} & MODULES.keys() - {m}
            for m in MODULES}


def cycles(graph):
    """The strongly connected components of more than one module (Tarjan, iterative)."""
    index, low, stack, on_stack, found = {}, {}, [], set(), []
    for root in graph:
        if root in index:
            continue
        work = [(root, iter(sorted(graph[root])))]
        index[root] = low[root] = len(index)
        stack.append(root)
        on_stack.add(root)
        while work:
            v, children = work[-1]
            w = next(children, None)
            if w is None:
                work.pop()
                if work:
                    low[work[-1][0]] = min(low[work[-1][0]], low[v])
                if low[v] == index[v]:
                    component = set()
                    while True:
                        u = stack.pop()
                        on_stack.discard(u)
                        component.add(u)
                        if u == v:
                            break
                    if len(component) > 1:
                        found.append(component)
            elif w not in index:
                index[w] = low[w] = len(index)
                stack.append(w)
                on_stack.add(w)
                work.append((w, iter(sorted(graph[w]))))
            elif w in on_stack:
                low[v] = min(low[v], index[w])
    return found


def test_the_cycle_finder_finds_a_cycle():
    assert cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [{"a", "b", "c"}]
    assert cycles({"a": {"b"}, "b": set()}) == []


def test_no_module_imports_itself_back_through_others():
    assert cycles(import_graph()) == []


@pytest.mark.parametrize("module", sorted(MODULES))
def test_no_private_name_is_imported_from_another_module(module):
    private = [f"line {line}: {mod}{'.' + name if name else ''}"
               for mod, name, _, line in imports(module)
               if target(mod, name) != module
               and (any(map(is_private, mod.split("."))) or (name and is_private(name)))]
    assert private == []


@pytest.mark.parametrize("module", sorted(m for m in MODULES
                                           if m.startswith("chatter_monitor.model")))
def test_the_physics_core_imports_nothing_else_of_the_package(module):
    outside = [mod for mod, _, _, _ in imports(module)
               if mod.split(".")[0] in PRODUCT and not mod.startswith("chatter_monitor.model")]
    assert outside == [], "pass paths or loaded data into the model instead"


@pytest.mark.parametrize("module", sorted(m for m in MODULES if m.startswith("msg_adapters")))
def test_msg_adapters_import_neither_ros_nor_the_package(module):
    bad = [mod for mod, _, _, _ in imports(module)
           if is_ros(mod) or mod.split(".")[0] == "chatter_monitor"]
    assert bad == []


@pytest.mark.parametrize("module", sorted(m for m in MODULES if m.split(".")[0] in PRODUCT
                                           and not m.startswith("chatter_monitor.ros")))
def test_only_the_ros_package_loads_ros_on_import(module):
    at_import = [mod for mod, _, top, _ in imports(module)
                 if top and (is_ros(mod) or mod.startswith("chatter_monitor.ros"))]
    assert at_import == [], "import ROS inside the function that needs it, or move it to ros/"


@pytest.mark.parametrize("module", sorted(m for m in MODULES if m.split(".")[0] in PRODUCT))
def test_the_product_does_not_import_the_repository_tools(module):
    tools = [mod for mod, _, _, _ in imports(module)
             if mod.split(".")[0] in set(TREES) - set(PRODUCT)]
    assert tools == []
