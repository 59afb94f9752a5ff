"""README.md's Python example runs as written (in a scratch directory holding examples/), and
writes the mesh it says it writes."""

import os
import re

from conftest import SOURCE_DIR


def test_readme_python_example_runs(tmp_path, monkeypatch):
    readme = (SOURCE_DIR / "README.md").read_text(encoding="utf-8")
    section = readme[readme.index("\n## Python\n"):]
    block = re.search(r"```python\n(.*?)```", section, re.S)
    assert block, "README.md has no python block under ## Python"
    os.symlink(SOURCE_DIR / "examples", tmp_path / "examples")
    monkeypatch.chdir(tmp_path)
    exec(compile(block.group(1), "README.md (## Python)", "exec"), {})
    stl = tmp_path / "bracket.stl"
    assert stl.exists() and stl.stat().st_size > 84 + 50


def test_python_md_example_runs(tmp_path, monkeypatch):
    """docs/python.md's Python example runs as written too, and writes its mesh."""
    doc = (SOURCE_DIR / "docs" / "python.md").read_text(encoding="utf-8")
    block = re.search(r"```python\n(.*?)```", doc, re.S)
    assert block, "docs/python.md has no python block"
    os.symlink(SOURCE_DIR / "examples", tmp_path / "examples")
    monkeypatch.chdir(tmp_path)
    exec(compile(block.group(1), "docs/python.md", "exec"), {})
    stl = tmp_path / "bracket.stl"
    assert stl.exists() and stl.stat().st_size > 84 + 50
