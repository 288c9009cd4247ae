"""The documentation's code runs and the references are current."""
import os
import re
import subprocess
import sys

import pytest

from railslip.config import load_config

ROOT = os.path.join(os.path.dirname(__file__), os.pardir)


def _python_blocks(path):
    with open(os.path.join(ROOT, path)) as fh:
        return re.findall(r"```python\n(.*?)```", fh.read(), re.S)


@pytest.mark.parametrize("path", ["README.md", "docs/api.md", "docs/vehicle.md"])
def test_python_examples_run(path, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    import matplotlib

    matplotlib.use("Agg")
    for block in _python_blocks(path):
        exec(compile(block, path, "exec"), {})


def test_cli_reference_is_current():
    res = subprocess.run([sys.executable, os.path.join(ROOT, "scripts", "make_cli_docs.py"),
                          "--check"], capture_output=True, text=True)
    assert res.returncode == 0, "docs/cli.md is stale: run python scripts/make_cli_docs.py"


@pytest.mark.parametrize("name", sorted(f for f in os.listdir(os.path.join(ROOT, "examples"))
                                        if f.startswith("simulate-") and f.endswith(".toml")))
def test_examples_parse(name):
    sc = load_config(os.path.join(ROOT, "examples", name))
    assert sc.dt > 0


def test_extending_shows_the_example_plugin_as_it_is():
    """docs/extending.md quotes examples/my_components.py verbatim."""
    blocks = _python_blocks("docs/extending.md")
    with open(os.path.join(ROOT, "examples", "my_components.py")) as fh:
        assert blocks[0] == fh.read()


def test_extending_example_runs(tmp_path, monkeypatch):
    import railslip
    from railslip import plugins
    from railslip.components import ADHESION_MODELS, CONTROLLERS

    monkeypatch.chdir(ROOT)
    try:
        exec(compile(_python_blocks("docs/extending.md")[1], "extending.md", "exec"), {})
    finally:
        for reg, name in ((ADHESION_MODELS, "burckhardt"), (CONTROLLERS, "feedforward")):
            if name in reg:
                reg.unregister(name)
        plugins.LOADED.clear()
        for mod in [m for m in sys.modules if m.startswith("railslip_plugin_my_components")]:
            del sys.modules[mod]
    assert railslip
