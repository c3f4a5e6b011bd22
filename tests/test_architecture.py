"""The layer contracts of pyproject.toml hold, can fail, and are the layers docs/architecture.md describes."""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PYPROJECT = ROOT / "pyproject.toml"
ARCHITECTURE = ROOT / "docs" / "architecture.md"


def lint_imports(package_parent: Path, config: Path, workdir: Path) -> subprocess.CompletedProcess:
    """import-linter over the ``armsight`` package found in ``package_parent``, in a fresh interpreter (it
    locates the package through the import path, which in this process already holds the installed one)."""
    env = dict(os.environ, PYTHONPATH=str(package_parent))
    code = ("import sys; from importlinter.cli import lint_imports; "
            "sys.exit(lint_imports(config_filename=sys.argv[1], no_cache=True, no_logo=True))")
    return subprocess.run([sys.executable, "-c", code, str(config)], cwd=workdir, env=env, capture_output=True,
                          text=True, timeout=300)


def contracts() -> list[dict]:
    return tomllib.loads(PYPROJECT.read_text())["tool"]["importlinter"]["contracts"]


def test_the_contracts_hold(tmp_path):
    run = lint_imports(ROOT, PYPROJECT, tmp_path)
    assert run.returncode == 0, run.stdout + run.stderr
    assert f"{len(contracts())} kept, 0 broken" in run.stdout


# (module that gets the import, the import, the contract it breaks)
FORBIDDEN = [
    ("geometry/transforms.py", "import armsight.cli.main", "Layers"),
    ("vision/blob.py", "import armsight.control.pid", "Layers"),
    ("apps/camera_view.py", "import armsight.sim.scenario", "Layers"),
    ("eval/localization.py", "from armsight.cli import main", "Layers"),
    ("transport/zenoh/router.py", "import armsight.graph.core", "Layers"),
    ("calibration/intrinsics.py", "from armsight.sim.workcell import Workcell", "Only bringup opens worlds"),
    ("cli/robot_fk.py", "from armsight.devices import cameras", "Only bringup opens worlds"),
    ("devices/clock.py", "import armsight.graph.core", "know nothing of the graph"),
]


@pytest.mark.parametrize(("module", "line", "contract"), FORBIDDEN, ids=[m for m, _, _ in FORBIDDEN])
def test_a_forbidden_import_breaks_a_contract(tmp_path, module, line, contract):
    copy = tmp_path / "src"
    shutil.copytree(ROOT / "armsight", copy / "armsight", ignore=shutil.ignore_patterns("__pycache__"))
    target = copy / "armsight" / module
    target.write_text(target.read_text() + f"\n{line}  # added by the test\n")
    config = tmp_path / "pyproject.toml"
    shutil.copy(PYPROJECT, config)
    run = lint_imports(copy, config, tmp_path)
    assert run.returncode != 0, run.stdout
    assert "1 broken" in run.stdout, run.stdout
    broken = " ".join(run.stdout.split("Broken contracts", 1)[1].split())  # undo the report's line wrapping
    assert contract in broken
    dotted = "armsight." + module.removesuffix(".py").replace("/", ".")
    assert dotted in broken, broken


def documented_layers() -> list[str]:
    """The fenced ```layers block of docs/architecture.md, one layer a line, top to bottom."""
    blocks = re.findall(r"^```layers\n(.*?)^```", ARCHITECTURE.read_text(), flags=re.S | re.M)
    assert len(blocks) == 1, "docs/architecture.md needs exactly one ```layers block"
    return [ln.strip() for ln in blocks[0].splitlines() if ln.strip()]


def test_the_documented_layers_are_the_contract():
    (layered,) = [c for c in contracts() if c["type"] == "layers"]
    assert documented_layers() == layered["layers"]


def test_every_package_is_in_a_layer():
    """A new top-level package is placed in the layers (and so in the document) before it lands."""
    (layered,) = [c for c in contracts() if c["type"] == "layers"]
    named = {m.strip().strip("()").removeprefix("armsight.") for layer in layered["layers"] for m in layer.split("|")}
    packages = {p.parent.name for p in (ROOT / "armsight").glob("*/__init__.py")}
    assert packages <= named, sorted(packages - named)
