"""The package's import structure: no cycles anywhere (function-level imports included), and
the layer order of ``[tool.importlinter]`` in pyproject.toml (checked by ``lint-imports`` in
``make lint`` as well)."""

from __future__ import annotations

import grimp
import networkx as nx
import pytest


@pytest.fixture(scope="module")
def graph():
    return grimp.build_graph("quadlab", cache_dir=None)


def test_no_import_cycle_anywhere_in_the_package(graph):
    g = nx.DiGraph()
    for module in graph.modules:
        g.add_node(module)
        for imported in graph.find_modules_directly_imported_by(module):
            g.add_edge(module, imported)
    cycles = [sorted(c) for c in nx.strongly_connected_components(g) if len(c) > 1]
    assert cycles == [], f"import cycles: {cycles}"


def test_no_module_imports_the_top_level_package(graph):
    # quadlab/__init__.py re-exports the public API; a module importing it back would make
    # every layer depend on every other.
    importers = sorted(graph.find_modules_that_directly_import("quadlab"))
    assert importers == []


LAYERS = ("util", "sim", "measure", "runs", "analysis", "studies")


@pytest.mark.parametrize("lower_index", range(len(LAYERS)))
def test_lower_layers_never_import_higher_ones(graph, lower_index):
    lower = f"quadlab.{LAYERS[lower_index]}"
    for higher in [f"quadlab.{name}" for name in LAYERS[lower_index + 1 :]] + ["quadlab.cli", "quadlab.bench"]:
        chains = graph.find_shortest_chains(importer=lower, imported=higher, as_packages=True)
        assert not chains, f"{lower} imports {higher}: {sorted(chains)[:3]}"


def test_the_core_subpackages_are_small_and_named():
    import quadlab.sim

    assert {"constants", "model", "gaits", "env"} <= {
        m.split(".")[-1] for m in grimp.build_graph("quadlab").modules if m.startswith("quadlab.sim.")
    }
    assert quadlab.sim.PlanarQuadrupedEnv is quadlab.PlanarQuadrupedEnv


def test_the_top_level_namespace_has_the_public_api():
    import quadlab

    for name in (
        "PlanarQuadrupedEnv",
        "ENV_ID",
        "GaitMap",
        "make_gait",
        "RunConfig",
        "evaluate",
        "train_run",
        "load_experiment",
        "claims_table",
        "__version__",
    ):
        assert hasattr(quadlab, name), name


def test_every_public_function_and_class_of_a_module_with_all_is_in_it():
    """The API pages document ``__all__``; a public function left out of it is missing from
    the reference, and a docstring that links to it breaks the book build."""
    import importlib
    import inspect
    import pkgutil

    import quadlab

    missing = {}
    for info in pkgutil.walk_packages(quadlab.__path__, "quadlab."):
        module = importlib.import_module(info.name)
        exported = getattr(module, "__all__", None)
        if exported is None:
            continue
        left_out = [
            name
            for name, obj in vars(module).items()
            if not name.startswith("_")
            and (inspect.isfunction(obj) or inspect.isclass(obj))
            and obj.__module__ == module.__name__
            and name not in exported
        ]
        if left_out:
            missing[info.name] = left_out
    assert not missing, f"public names missing from __all__: {missing}"
