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
