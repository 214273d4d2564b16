"""The README's Python examples run as written: every ```python block of the section
"Python", in order, in one namespace, from a scratch folder that sees the repository's
examples/ (outputs land in the scratch folder)."""

import os
import re

from conftest import ROOT


def test_readme_python_blocks_run(tmp_path):
    text = (ROOT / "README.md").read_text()
    section = text[text.index("\n## Python\n") :]
    section = section[: section.index("\n## ", 1)]
    blocks = re.findall(r"```python\n(.*?)```", section, re.S)
    assert len(blocks) >= 6
    (tmp_path / "examples").symlink_to(ROOT / "examples")
    cwd = os.getcwd()
    os.chdir(tmp_path)
    try:
        namespace = {}
        for k, code in enumerate(blocks):
            exec(compile(code, f"README.md python block {k + 1}", "exec"), namespace)
    finally:
        os.chdir(cwd)
    assert (tmp_path / "smile.png").exists() and (tmp_path / "bent.ply").exists()
    assert namespace["fit"]["landmark_rms_px"] < 20
