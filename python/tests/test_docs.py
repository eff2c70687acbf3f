"""The README's Python examples and the package docstrings run as written."""

import doctest
import re
from pathlib import Path

import contikin

README = Path(__file__).resolve().parents[2] / "README.md"


def test_readme_python_blocks_run():
    blocks = re.findall(r"```python\n(.*?)```", README.read_text(), flags=re.S)
    assert blocks, "the README has Python examples"
    for block in blocks:
        exec(compile(block, str(README), "exec"), {})


def test_docstring_examples():
    failures, tried = doctest.testmod(contikin, verbose=False)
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
