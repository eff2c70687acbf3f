"""The README's Python examples and the package docstrings run as written."""

import doctest
import re
from pathlib import Path

import pytest

import contikin

README = Path(__file__).resolve().parents[2] / "README.md"


DOCS = sorted((README.parent / "docs").glob("*.md"))


def test_readme_python_blocks_run():
    blocks = re.findall(r"```python\n(.*?)```", README.read_text(), flags=re.S)
    assert blocks, "the README has Python examples"
    for block in blocks:
        exec(compile(block, str(README), "exec"), {})


def test_docs_python_blocks_run():
    ran = 0
    for page in DOCS:
        for block in re.findall(r"```python\n(.*?)```", page.read_text(), flags=re.S):
            exec(compile(block, str(page), "exec"), {})
            ran += 1
    assert ran >= 4, "the docs have Python examples"


def test_every_local_link_in_the_docs_exists():
    pages = [README, README.parent / "ARCHITECTURE.md", README.parent / "CHANGELOG.md",
             README.parent / "benches/RESULTS.md", *DOCS]
    for page in pages:
        for target in re.findall(r"\]\(([^)#]+)\)", page.read_text()):
            if "://" in target:
                continue
            assert (page.parent / target).exists(), (page.name, target)


@pytest.mark.parametrize("module", ["contikin", "contikin.workspace_map", "contikin.design_sweep"])
def test_docstring_examples(module):
    import importlib

    failures, tried = doctest.testmod(importlib.import_module(module), verbose=False)
    assert tried > 0 and failures == 0


def test_every_public_name_in_the_stubs_is_documented():
    import ast

    stub = Path(contikin.__file__).with_name("_contikin.pyi")
    tree = ast.parse(stub.read_text())
    missing = []
    for node in ast.walk(tree):
        if isinstance(node, (ast.ClassDef, ast.FunctionDef)) and not node.name.startswith("_"):
            if ast.get_docstring(node) is None:
                missing.append(node.name)
    assert missing == []


def test_readme_layout_table_names_every_source_file():
    """Each crate's rows (its own and the indented ones under it) name every file in its src/."""
    root = README.parent
    layout = README.read_text().split("## Layout", 1)[1].split("\n## ", 1)[0]
    named: dict[str, set[str]] = {}
    crate = None
    for row in (line for line in layout.splitlines() if line.startswith("| `")):
        head = re.match(r"\| `crates/([\w-]+)`", row)
        if head:
            crate = head.group(1)
        elif not row.startswith("| `  "):
            crate = None
        if crate is not None:
            tokens = {t.strip().removeprefix("src/") for t in re.findall(r"`([^`]+)`", row)}
            named.setdefault(crate, set()).update(tokens)
    for crate in ("contikin", "servo-link", "contikin-py"):
        src = root / "crates" / crate / "src"
        for f in sorted(src.rglob("*.rs")):
            name = f.relative_to(src).as_posix()
            if name == "lib.rs" and crate != "contikin-py":
                continue
            in_dir = name.split("/")[0] + "/" in named[crate]
            assert name in named[crate] or in_dir, (crate, name)
