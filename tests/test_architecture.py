"""The package's shape: a lazy public API, one-way imports (no cycles, functions included;
between packages only downward, in the order ``docs/architecture.md`` draws), reusable parts
that know nothing of the papers, and no global matplotlib state."""

import ast
import subprocess
import sys
from pathlib import Path

import pytest

import forcelab

SRC = Path(forcelab.__file__).parent
#: Reusable parts: they must not import a study, the catalog, the report or the CLI.
REUSABLE = ("adaptive_laws", "approximators", "controllers", "environments", "estimators",
            "faults", "filters", "identification", "metrics", "plants", "references", "robots",
            "robust_terms", "robust_terms_compiled",
            "sensors", "signals", "sim", "small_linalg", "stability", "synthesis", "transmissions",
            "validation", "config")
APPLICATION = ("forcelab.studies", "forcelab.scenarios", "forcelab.report", "forcelab.cli",
               "forcelab.tasks")


#: The package order of docs/architecture.md, top to bottom. A unit is a top-level package or
#: module of forcelab, each study (``studies.<x>``) its own. An import may only go to a unit
#: of a later layer; within a layer only the last one (the reusable parts, whose module-level
#: cycles the cycle test catches) may import across units: two studies never import each other.
LAYERS = (
    ("__main__",),
    ("cli",),
    ("app",),                        # runs catalog entries by name: faults, bench, estimation
    ("scenarios",),                  # the catalog, sweeps, Monte Carlo
    ("comparison",),                 # common tasks × controllers
    ("studies", "studies.*"),         # every study (a new one edits nothing shared)
    ("report",),                     # generic figures, tables, claims, conditions
    ("tasks",),                      # tasks several studies share
    ("scenario",),
    ("identified",),                 # nominal.source and the wrist tool, identified first
    ("sections", "verdicts"),
    ("hardware",),                   # the loop on a real arm (reusable parts only below it)
    REUSABLE + ("files", "provenance", "rotations", "safety"),
)


def module_name(path: Path) -> str:
    parts = path.relative_to(SRC.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


MODULES = {module_name(p): p for p in SRC.rglob("*.py")}


def _resolve(name: str) -> str | None:
    """The forcelab module ``name`` refers to, or its nearest enclosing one."""
    while name and name not in MODULES:
        name = name.rpartition(".")[0]
    return name or None


def imports(module: str) -> set[str]:
    """Every forcelab module ``module`` imports, anywhere in the file (functions included)."""
    path = MODULES[module]
    package = module if path.name == "__init__.py" else module.rpartition(".")[0]
    out = set()
    for node in ast.walk(ast.parse(path.read_text())):
        targets = []
        if isinstance(node, ast.Import):
            targets = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                up = package.split(".")[: len(package.split(".")) - node.level + 1]
                base = ".".join(up + ([base] if base else []))
            targets = [f"{base}.{a.name}" for a in node.names] + [base]
        for t in targets:
            if t.startswith("forcelab"):
                r = _resolve(t)
                if r and r != module:
                    out.add(r)
    # Importing forcelab.a.b from outside forcelab.a runs forcelab/a/__init__ first.
    for target in list(out):
        parent = target.rpartition(".")[0]
        while parent.count("."):
            if not (module + ".").startswith(parent + "."):
                out.add(parent)
            parent = parent.rpartition(".")[0]
    return out


def graph() -> dict[str, set[str]]:
    g = {m: imports(m) for m in MODULES}
    # The catalog finds the studies dynamically (importlib): count those edges too.
    studies = [m for m in MODULES if m.count(".") == 3 and m.startswith("forcelab.studies.")]
    g["forcelab.scenarios.catalog"] |= set(studies)
    return g


def unit(module: str) -> str | None:
    """The unit of LAYERS ``module`` belongs to (``None`` for ``forcelab`` itself, whose
    ``__init__`` loads everything lazily by name)."""
    parts = module.split(".")[1:]
    if not parts:
        return None
    return ".".join(parts[:2]) if parts[0] == "studies" and len(parts) > 1 else parts[0]


def upward_imports(g, layers=LAYERS) -> list[str]:
    """Every import edge between units that does not go down ``layers`` (as
    ``"a -> b (module -> module)"``); also a unit no layer declares."""
    bad = []
    for m in sorted(g):
        a = unit(m)
        for d in sorted(g[m]):
            b = unit(d)
            if a is None or b is None or a == b:
                continue
            ra, rb = layer_of(a, layers), layer_of(b, layers)
            if ra is None or rb is None:
                bad.append(f"{a if ra is None else b}: in no layer ({m} -> {d})")
            elif ra > rb or (ra == rb and ra != len(layers) - 1):
                bad.append(f"{a} -> {b} ({m} -> {d})")
    return bad


def layer_of(u: str, layers=LAYERS) -> int | None:
    """The index of the layer that declares unit ``u`` (``"studies.*"`` stands for every
    study), or ``None``."""
    for i, layer in enumerate(layers):
        if u in layer or (u.startswith("studies.") and "studies.*" in layer):
            return i
    return None


def find_cycle(g):
    state, stack = {}, []

    def visit(m):
        state[m] = 1
        stack.append(m)
        for n in sorted(g[m]):
            if state.get(n) == 1:
                return stack[stack.index(n):] + [n]
            if n not in state and (c := visit(n)):
                return c
        state[m] = 2
        stack.pop()
        return None

    for m in sorted(g):
        if m not in state and (c := visit(m)):
            return c
    return None


def longest_chain(g) -> list[str]:
    memo = {}

    def chain(m):
        if m not in memo:
            memo[m] = [m] + max((chain(n) for n in g[m]), key=len, default=[])
        return memo[m]

    return max((chain(m) for m in g), key=len)


def test_the_import_graph_has_no_cycle_counting_imports_inside_functions():
    g = graph()
    assert find_cycle(g) is None, " -> ".join(find_cycle(g))
    assert len(longest_chain(g)) >= 3          # the graph is real (sanity)


def test_the_cycle_finder_finds_a_planted_cycle():
    g = graph()
    g["forcelab.controllers.base"] |= {"forcelab.studies.zhou.report"}
    assert find_cycle(g) is not None


def test_every_import_between_packages_goes_down_the_declared_order():
    g = graph()
    units = {unit(m) for m in g} - {None}
    assert all(layer_of(u) is not None for u in units), [u for u in units if layer_of(u) is None]
    bad = upward_imports(g)
    assert not bad, "\n".join(bad)
    # the order is real: the catalog imports the studies, the studies the report
    assert any(d.startswith("forcelab.studies.zhou") for d in g["forcelab.scenarios.catalog"])
    assert "forcelab.report.tables" in g["forcelab.studies.zhou.report"]


def test_the_package_order_check_fails_on_a_planted_upward_or_sideways_import():
    g = graph()
    g["forcelab.sim.simulate"] = g["forcelab.sim.simulate"] | {"forcelab.scenarios.catalog"}
    g["forcelab.studies.zhou.report"] = g["forcelab.studies.zhou.report"] | {
        "forcelab.studies.huang.report"}
    g["forcelab.report.tables"] = g["forcelab.report.tables"] | {"forcelab.app.faults"}
    bad = upward_imports(g)
    assert any(b.startswith("sim -> scenarios (forcelab.sim.simulate") for b in bad), bad
    assert any(b.startswith("studies.zhou -> studies.huang") for b in bad), bad
    assert any(b.startswith("report -> app") for b in bad), bad
    # and on a made-up package no layer declares
    assert upward_imports({"forcelab.newpkg.x": {"forcelab.sim"}}) == [
        "newpkg: in no layer (forcelab.newpkg.x -> forcelab.sim)"]


def test_synthesis_defines_nothing_of_a_paper():
    """Paper B's plant, perturbation set and printed gains live in ``studies/zhou/problem.py``;
    the LMI layer's names say what they compute, not whose paper they come from."""
    for m, path in MODULES.items():
        if m.startswith("forcelab.synthesis"):
            for node in ast.walk(ast.parse(path.read_text())):
                name = getattr(node, "name", None) or (
                    node.id if isinstance(node, ast.Name) and isinstance(node.ctx, ast.Store)
                    else None)
                assert not (name and "zhou" in name.lower()), f"{m} defines {name}"


def test_reusable_parts_import_nothing_paper_specific():
    g = graph()
    for m, deps in g.items():
        if m.count(".") and m.split(".")[1] in REUSABLE:
            bad = {d for d in deps if d.startswith(APPLICATION)}
            assert not bad, f"{m} imports {sorted(bad)}"


def test_the_package_never_switches_the_matplotlib_backend_or_uses_pyplot():
    for m, path in MODULES.items():
        tree = ast.parse(path.read_text())
        for node in ast.walk(tree):
            if isinstance(node, (ast.Import, ast.ImportFrom)):
                names = [a.name for a in node.names] + [getattr(node, "module", "") or ""]
                assert not any("pyplot" in n for n in names), m
            if (isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute)
                    and node.func.attr == "use" and isinstance(node.func.value, ast.Name)
                    and node.func.value.id == "matplotlib"):
                pytest.fail(f"{m} calls matplotlib.use")


def test_import_forcelab_is_lazy():
    """``import forcelab`` loads none of the heavy dependencies (it stays well under 0.5 s;
    the time itself is measured in benchmarks, not here)."""
    code = ("import sys, forcelab; heavy = [m for m in ('numpy', 'pinocchio', 'matplotlib', "
            "'cvxpy', 'mujoco', 'scipy') if m in sys.modules]; print(','.join(heavy))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout.strip()
    assert out == ""


@pytest.mark.parametrize("name", forcelab.SUBMODULES)
def test_every_public_subpackage_is_an_attribute(name):
    mod = getattr(forcelab, name)
    assert mod.__name__ == f"forcelab.{name}"
    assert name in dir(forcelab)


def test_entry_points_and_unknown_attributes():
    assert forcelab.robots.get("planar-2dof").nq == 2
    assert callable(forcelab.run) and callable(forcelab.simulate) and callable(forcelab.sweep)
    assert issubclass(forcelab.SimulationDiverged, RuntimeError)
    with pytest.raises(AttributeError, match="no attribute 'robot'"):
        forcelab.robot


def test_one_name_per_class_across_the_controllers_and_estimators():
    """Issue 24: two different classes were both called ``ImpedanceGains`` (the Cartesian
    impedance law's and Paper A Method 2's target impedance); a name means one thing."""
    import importlib
    import inspect
    import pkgutil

    seen: dict = {}
    for pkg_name in ("forcelab.controllers", "forcelab.estimators"):
        pkg = importlib.import_module(pkg_name)
        for info in pkgutil.iter_modules(pkg.__path__):
            mod = importlib.import_module(f"{pkg_name}.{info.name}")
            for name, obj in inspect.getmembers(mod, inspect.isclass):
                if obj.__module__ == mod.__name__:
                    seen.setdefault(name, set()).add(mod.__name__)
    clashes = {name: sorted(mods) for name, mods in seen.items() if len(mods) > 1}
    assert not clashes, clashes


def _kernel_modules() -> set[str]:
    """The modules that define numba kernels."""
    return {m for m, p in MODULES.items() if "njit(" in p.read_text()}


def _digest(module: str) -> str:
    import hashlib
    return hashlib.sha256(MODULES[module].read_bytes()).hexdigest()[:12]


def _compiled_in(module: str) -> set[str]:
    """The forcelab modules whose names ``module``'s jitted functions use (a kernel it
    calls, a constant numba freezes into the compiled code)."""
    tree = ast.parse(MODULES[module].read_text())
    origin = {}
    for node in tree.body:
        if isinstance(node, ast.ImportFrom) and (node.module or "").startswith("forcelab"):
            for alias in node.names:
                origin[alias.asname or alias.name] = _resolve(node.module)
    used = set()
    for node in tree.body:
        if isinstance(node, ast.FunctionDef) and any(
                "jit" in ast.unparse(d) for d in node.decorator_list):
            used |= {n.id for n in ast.walk(node) if isinstance(n, ast.Name)}
    return {origin[n] for n in used if n in origin and origin[n] != module}


def test_a_kernel_module_names_the_kernel_sources_it_compiles_in():
    """numba's cache of a kernel is keyed by its own file's stamp only: a kernel that
    compiles in another module's kernels (or constants) would keep the old code after that
    module changes (a git pull, an edit). Each such module declares the digests of those
    sources (``KERNEL_SOURCES``), so that a change there changes it too; this test fails,
    with the values to write, when one is missing or stale."""
    import importlib
    kernels, stale = _kernel_modules(), []
    for m in sorted(kernels):
        needed = _compiled_in(m)
        declared = getattr(importlib.import_module(m), "KERNEL_SOURCES", {})
        want = {d: _digest(d) for d in sorted(needed | set(declared))}
        if declared != want:
            stale.append(f"{m}: KERNEL_SOURCES = {want}")
    assert not stale, "\n".join(stale)


def test_the_kernel_sources_check_sees_a_stale_digest(monkeypatch):
    import forcelab.sim.compiled_run as cr
    monkeypatch.setitem(cr.KERNEL_SOURCES, "forcelab.plants.serial_chain", "0" * 12)
    with pytest.raises(AssertionError, match="compiled_run"):
        test_a_kernel_module_names_the_kernel_sources_it_compiles_in()


def test_the_kernel_sources_check_sees_constants_and_kernels_compiled_in():
    """``compiled_run``'s kernels use ``joint_stops.STOP_BAND`` (a constant numba freezes)
    and ``serial_chain``'s kernels; a name used only outside the jitted functions (its
    ``JointStops`` class) would not count."""
    got = _compiled_in("forcelab.sim.compiled_run")
    assert {"forcelab.plants.joint_stops", "forcelab.plants.serial_chain",
            "forcelab.controllers.impedance_compiled"} <= got
    assert "forcelab.signals" not in got            # Truth: built in Python only
