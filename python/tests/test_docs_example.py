"""The Python session of docs/python.md ("A session"), run as written: growth, a DEM charging result, Er."""
import os
import re
import subprocess
import sys


def test_docs_session_runs(source_dir, tmp_path):
    text = open(os.path.join(source_dir, "docs/python.md"), encoding="utf-8").read()
    m = re.search(r"## A session\n.*?```python\n(.*?)```", text, re.S)
    assert m, "docs/python.md has no '## A session' section with a python block"
    code = m.group(1)
    # Run from a folder that sees the checkout's configs/ and tests/ as the docs assume (the repository root).
    for d in ("configs", "tests"):
        os.symlink(os.path.join(source_dir, d), tmp_path / d)
    r = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, capture_output=True, text=True,
                       env=dict(os.environ))
    assert r.returncode == 0, r.stderr
    # The session prints Er per circle of the self-adaption model: two finite, positive numbers.
    last = r.stdout.strip().splitlines()[-1]
    nums = [float(x) for x in re.findall(r"[-+]?\d+\.\d+(?:e[-+]?\d+)?", last)]
    assert len(nums) == 2 and all(x > 0 for x in nums), r.stdout
    assert os.path.isfile(tmp_path / "model.h5")
