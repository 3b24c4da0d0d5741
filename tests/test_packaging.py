"""Packaging: `pip install .` and `pip install -e .` both give a working `astarlab`.

Known pitfall: a root folder named `astarlab/` would shadow an installed, non-editable
package whenever the repo root is on sys.path. The repo root itself is the package here
(setuptools package-dir mapping), so that folder does not exist; these tests prove the
installed copy is what gets imported, from the repo root and from elsewhere.
"""

from __future__ import annotations

import importlib.metadata
import json
import os
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

PROBE = (
    "import astarlab, astarlab.planners, astarlab.envs, astarlab.agents, gymnasium as gym;"
    "print(astarlab.__file__); print(astarlab.ENV_ID in gym.registry)"
)


def _probe(cwd: Path, extra_path: Path | None = None) -> list[str]:
    env = dict(os.environ)
    if extra_path is not None:
        env["PYTHONPATH"] = str(extra_path)
    out = subprocess.run(
        [sys.executable, "-c", PROBE], cwd=cwd, env=env, capture_output=True, text=True, timeout=120
    )
    assert out.returncode == 0, out.stderr
    return out.stdout.split()


def test_no_root_folder_shadows_the_package():
    assert not (ROOT / "astarlab").exists()


@pytest.fixture(scope="module")
def wheel_site(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("wheel")
    build = [sys.executable, "-m", "pip", "wheel", "-q", "--no-deps", "-w", str(tmp / "dist"), str(ROOT)]
    try:
        import setuptools  # noqa: F401

        build.insert(4, "--no-build-isolation")
    except ImportError:  # pragma: no cover - isolated build fetches setuptools
        pass
    subprocess.run(build, check=True, capture_output=True, timeout=300, cwd=tmp)
    wheels = list((tmp / "dist").glob("astarlab-*.whl"))
    assert len(wheels) == 1
    site = tmp / "site"
    subprocess.run(
        [sys.executable, "-m", "pip", "install", "-q", "--no-deps", "--target", str(site), str(wheels[0])],
        check=True,
        capture_output=True,
        timeout=300,
    )
    return wheels[0], site


def test_wheel_holds_the_package_and_its_data(wheel_site):
    wheel, _ = wheel_site
    names = set(zipfile.ZipFile(wheel).namelist())
    for required in (
        "astarlab/__init__.py",
        "astarlab/evaluate.py",
        "astarlab/planners/__init__.py",
        "astarlab/envs/__init__.py",
        "astarlab/envs/maps/lab.yaml",
        "astarlab/envs/maps/lab.pgm",
        "astarlab/agents/__init__.py",
        "astarlab/evaluation/__init__.py",
        "astarlab/evaluation/paper.py",
        "astarlab/paper_published.json",
        "astarlab/envs/physics.py",
        "astarlab/envs/people/__init__.py",
        "astarlab/envs/people/model.py",
    ):
        assert required in names, required
    assert not any(n.startswith(("tests/", "astarlab/tests/", "benchmarks/", "scripts/", "astarlab/scripts/"))
                   for n in names)  # fmt: skip


@pytest.mark.parametrize("where", ["repo_root", "elsewhere"])
def test_non_editable_install_is_what_imports(wheel_site, tmp_path, where):
    _, site = wheel_site
    cwd = ROOT if where == "repo_root" else tmp_path
    file, registered = _probe(cwd, extra_path=site)
    assert Path(file).resolve() == (site / "astarlab" / "__init__.py").resolve()
    assert registered == "True"


def _installed_editable() -> bool:
    # Look at every `astarlab` distribution: with the repo root on sys.path, the build's own
    # `astarlab.egg-info` folder there is found first and has no direct_url.json.
    for dist in importlib.metadata.distributions(name="astarlab"):
        text = dist.read_text("direct_url.json")
        if text and json.loads(text).get("dir_info", {}).get("editable", False):
            return True
    return False


@pytest.mark.skipif(not _installed_editable(), reason="the test venv has a non-editable install")
@pytest.mark.parametrize("where", ["repo_root", "elsewhere"])
def test_editable_install_imports_the_work_tree(tmp_path, where):
    cwd = ROOT if where == "repo_root" else tmp_path
    file, registered = _probe(cwd)
    assert Path(file).resolve() == (ROOT / "__init__.py").resolve()
    assert registered == "True"


def test_pymunk_pin_matches_the_adapters_supported_range():
    tomllib = pytest.importorskip("tomllib")  # Python 3.11+

    from astarlab.envs import physics

    deps = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["dependencies"]
    (pin,) = [d for d in deps if d.startswith("pymunk")]
    (lo_major, lo_minor), (hi_major, hi_minor) = physics.SUPPORTED
    assert pin == f"pymunk>={lo_major}.{lo_minor},<{hi_major}", (pin, physics.SUPPORTED)


def test_every_code_folder_is_a_listed_package():
    tomllib = pytest.importorskip("tomllib")  # Python 3.11+

    listed = set(tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]["packages"])
    found = set()
    for top in ("planners", "envs", "agents", "evaluation"):
        for init in (ROOT / top).rglob("__init__.py"):
            rel = init.parent.relative_to(ROOT)
            found.add(".".join(["astarlab", *rel.parts]))
    assert found <= listed, f"add to pyproject.toml [tool.setuptools] packages: {sorted(found - listed)}"
