"""The layout stays easy to see: no import cycle (type-only imports included), the layers of
the import contract kept, short modules and functions, thin commands, every file name in one
place, lint, format and types clean, the docs' layout in step with the
code."""

import ast
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
PACKAGE = ROOT / "couette_dem"
MAX_MODULE_LINES = 420  # one concern a module: split along its concerns, not by squeezing lines
MAX_FUNCTION_LINES = 80  # body lines, docstring excluded


def _modules():
    out = {}
    for path in PACKAGE.rglob("*.py"):
        parts = path.relative_to(ROOT).with_suffix("").parts
        name = ".".join(parts[:-1] if parts[-1] == "__init__" else parts)
        out[name] = path
    return out


def _imports(name, path, modules):
    """Package modules imported by ``name``, at run time or for annotations only
    (``if TYPE_CHECKING`` blocks count: a circle of annotations is still a circle)."""
    package = name if path.name == "__init__.py" else name.rsplit(".", 1)[0]
    found = set()

    def visit(node):
        for child in ast.iter_child_nodes(node):
            if isinstance(child, ast.ImportFrom):
                if child.level:
                    base = package.split(".")[: len(package.split(".")) - child.level + 1]
                    target = ".".join(base + ([child.module] if child.module else []))
                else:
                    target = child.module or ""
                for cand in [target] + [f"{target}.{a.name}" for a in child.names]:
                    if cand in modules and cand != name:
                        found.add(cand)
            elif isinstance(child, ast.Import):
                found.update(a.name for a in child.names if a.name in modules)
            visit(child)

    visit(ast.parse(path.read_text()))
    # a package importing its own sub-modules (registration) is not a cycle
    return {m for m in found if not m.startswith(name + ".")}


def test_no_import_cycle():
    modules = _modules()
    graph = {m: _imports(m, p, modules) for m, p in modules.items()}
    state, cycles = {}, []

    def dfs(u, stack):
        state[u] = "open"
        stack.append(u)
        for v in sorted(graph[u]):
            if state.get(v) == "open":
                cycles.append(stack[stack.index(v) :] + [v])
            elif v not in state:
                dfs(v, stack)
        stack.pop()
        state[u] = "done"

    for m in sorted(graph):
        if m not in state:
            dfs(m, [])
    # a sub-module importing its own package's __init__ (e.g. a version) is fine
    real = [c for c in cycles if not all(a.startswith(c[0]) or c[0].startswith(a) for a in c)]
    assert not real, "import cycles: " + "; ".join(" -> ".join(c) for c in real)


def test_modules_and_functions_are_short():
    long_modules, long_functions = [], []
    for name, path in _modules().items():
        text = path.read_text()
        if len(text.splitlines()) > MAX_MODULE_LINES:
            long_modules.append(f"{name} ({len(text.splitlines())} lines)")
        for node in ast.walk(ast.parse(text)):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                first = node.body[0]
                doc = isinstance(first, ast.Expr) and isinstance(first.value, ast.Constant)
                start = first.end_lineno + 1 if doc and len(node.body) > 1 else first.lineno
                if node.end_lineno - start + 1 > MAX_FUNCTION_LINES:
                    long_functions.append(f"{name}.{node.name} ({node.end_lineno - start + 1} lines)")
    assert not long_modules, f"modules over {MAX_MODULE_LINES} lines: {long_modules}"
    assert not long_functions, f"functions over {MAX_FUNCTION_LINES} lines: {long_functions}"


def test_readme_layout_names_every_room():
    """Every subpackage (``name/``) and every module outside one (``name``) is in the layout."""
    development = (ROOT / "docs" / "development.md").read_text()
    layout = development[development.index("## Layout") :]
    top = sorted(p.stem for p in PACKAGE.glob("*.py") if p.stem not in ("__init__", "__main__"))
    rooms = sorted(
        str(p.relative_to(PACKAGE)) for p in PACKAGE.rglob("*") if p.is_dir() and (p / "__init__.py").is_file()
    )
    missing = [m for m in top if f"`{m}`" not in layout] + [r for r in rooms if f"`{r}/`" not in layout]
    assert not missing, f"README's layout does not describe {missing}"


TESTS = ROOT / "tests"
PROJECT_TESTS = Path("project")  # the tests of the project as a whole: docs, layout, stored decks, pages


def test_the_tests_mirror_the_package():
    """Every test module lives in the folder of ``tests/`` named as the room it tests
    (``tests/engine/`` for ``couette_dem/engine/``), or in ``tests/project/``; every folder is a
    package, so that a test imports the shared helpers as ``tests.scenes``."""
    misplaced, folders = [], set()
    for path in sorted(TESTS.rglob("test_*.py")):
        folder = path.parent.relative_to(TESTS)
        if folder.parts[:1] == ("data",):
            continue
        if folder != PROJECT_TESTS and (folder == Path(".") or not (PACKAGE / folder / "__init__.py").is_file()):
            misplaced.append(str(path.relative_to(ROOT)))
        folders.update(folder.parents)
        folders.add(folder)
    not_packages = sorted(str(f) for f in folders if not (TESTS / f / "__init__.py").is_file())
    assert not misplaced, f"test modules outside a folder that mirrors a room of couette_dem/: {misplaced}"
    assert not not_packages, f"folders of tests/ without __init__.py: {not_packages}"


def test_the_longest_test_files_handed_out_first_exist():
    """tests/conftest.py hands its LONGEST_FIRST files to the workers first: each one is a test
    module of the suite, named once (a file renamed or moved would silently go back to the end)."""
    from tests.conftest import LONGEST_FIRST

    assert len(set(LONGEST_FIRST)) == len(LONGEST_FIRST)
    missing = [name for name in LONGEST_FIRST if not (TESTS / name).is_file()]
    assert not missing, f"LONGEST_FIRST names files that are not in tests/: {missing}"


def test_the_top_level_holds_about_ten_rooms():
    entries = [p.name for p in PACKAGE.iterdir() if not p.name.startswith(("__", "."))]
    assert len(entries) <= 14, sorted(entries)


MAX_CLI_LINES = 150


def test_commands_are_thin():
    long = {p.name: n for p in (PACKAGE / "cli").glob("*.py") if (n := len(p.read_text().splitlines())) > MAX_CLI_LINES}
    assert not long, f"cli modules over {MAX_CLI_LINES} lines: {long}"


def _file_names():
    """Every file name that :mod:`couette_dem.common.files` defines."""
    from couette_dem.common import files

    names = set()
    for value in vars(files).values():
        if isinstance(value, str) and "." in value and " " not in value:
            names.add(value)
        elif isinstance(value, (tuple, list)):
            names.update(v for v in value if isinstance(v, str))
        elif isinstance(value, dict):
            names.update(v for v in value.values() if isinstance(v, str))
    return {n for n in names if "." in n}


def test_no_file_name_is_written_outside_the_files_module():
    """A string constant of the code that is a run folder's, a bed's or a sweep's file name
    appears only in ``common/files.py`` (prose that mentions one is fine)."""
    names = _file_names()
    assert {"trace.h5", "provenance.json", "scene.toml", "particles.dump", "bed.json"} <= names
    found = []
    for name, path in _modules().items():
        if name == "couette_dem.common.files":
            continue
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Constant) and isinstance(node.value, str) and node.value in names:
                found.append(f"{path.relative_to(ROOT)}:{node.lineno}: {node.value!r}")
    assert not found, "file names outside common/files.py: " + "; ".join(found)


def _tool(name):
    """The command ``name`` of this Python's environment (installed with the test extras)."""
    here = Path(sys.executable).parent / name
    return str(here) if here.exists() else shutil.which(name) or name


@pytest.mark.parametrize(
    "argv",
    [
        ["lint-imports"],
        ["ruff", "check", "couette_dem", "tests", "scripts"],
        ["ruff", "format", "--check", "couette_dem", "tests", "scripts"],
        ["mypy"],
    ],
    ids=["layers", "ruff", "format", "mypy"],
)
def test_the_house_is_clean(argv):
    """The import layers (pyproject's contract), lint, format and types, as pre-commit runs them."""
    out = subprocess.run([_tool(argv[0]), *argv[1:]], cwd=ROOT, capture_output=True, text=True)
    assert out.returncode == 0, out.stdout[-4000:] + out.stderr[-2000:]


@pytest.mark.parametrize("script", sorted(p.name for p in (ROOT / "scripts").glob("*.py")))
def test_scripts_need_no_path_hack(script):
    text = (ROOT / "scripts" / script).read_text()
    assert "sys.path" not in text and "from tests" not in text


#: a script is a driver: at most this many lines besides its docstring, and no function but these
MAX_SCRIPT_LINES = 60
SCRIPT_FUNCTIONS = {"main", "_parser"}


@pytest.mark.parametrize("script", sorted(p.name for p in (ROOT / "scripts").glob("*.py")))
def test_scripts_are_thin_drivers(script):
    """Every ``scripts/*.py`` parses its arguments and calls the package: a formula, a fit, a
    cost model or a table's layout there is library code that escaped the rules above. It
    defines no function but ``main`` (and a ``_parser``), no class, reads no provenance (the
    typed record does: :meth:`couette_dem.runs.folder.RunFolder.record`), and is short."""
    text = (ROOT / "scripts" / script).read_text()
    tree = ast.parse(text)
    doc = ast.get_docstring(tree, clean=False)
    lines = len(text.splitlines()) - (tree.body[0].end_lineno if doc is not None else 0)
    assert lines <= MAX_SCRIPT_LINES, f"{script}: {lines} lines besides its docstring (at most {MAX_SCRIPT_LINES})"
    defined = [n for n in ast.walk(tree) if isinstance(n, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef))]
    extra = [n.name for n in defined if isinstance(n, ast.ClassDef) or n.name not in SCRIPT_FUNCTIONS]
    assert not extra, f"{script} defines {extra}: move them into the package"
    assert "provenance" not in text and "stages" not in text, f"{script} reads provenance: use RunFolder.record()"
