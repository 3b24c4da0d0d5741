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
def wheel_build(tmp_path_factory):
    """``pip wheel -v`` of the repo: the wheel and the build log (setuptools' own output included)."""
    tmp = tmp_path_factory.mktemp("wheel")
    build = [sys.executable, "-m", "pip", "wheel", "-v", "--no-deps", "-w", str(tmp / "dist"), str(ROOT)]
    try:
        import setuptools  # noqa: F401

        build.insert(4, "--no-build-isolation")
    except ImportError:  # pragma: no cover - isolated build fetches setuptools
        pass
    out = subprocess.run(build, capture_output=True, text=True, timeout=300, cwd=tmp)
    assert out.returncode == 0, out.stderr[-3000:]
    wheels = list((tmp / "dist").glob("astarlab-*.whl"))
    assert len(wheels) == 1
    return wheels[0], out.stdout + out.stderr


@pytest.fixture(scope="module")
def wheel_site(wheel_build, tmp_path_factory):
    wheel, _ = wheel_build
    site = tmp_path_factory.mktemp("site")
    subprocess.run(
        [sys.executable, "-m", "pip", "install", "-q", "--no-deps", "--target", str(site), str(wheel)],
        check=True,
        capture_output=True,
        timeout=300,
    )
    return wheel, site


def test_build_prints_no_packaging_warning(wheel_build):
    _, log = wheel_build
    assert "running bdist_wheel" in log  # the log holds setuptools' output, so the check below can fail
    assert "absent from the `packages` configuration" not in log and "absent from" not in log, [
        line for line in log.splitlines() if "absent" in line]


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
        "astarlab/agents/checkpoints/ppo_lab.zip",
        "astarlab/agents/checkpoints/vecnormalize.pkl",
        "astarlab/agents/checkpoints/policy_config.json",
        "astarlab/agents/hyperparams/ppo.yml",
        "astarlab/agents/hyperparams/sac.yml",
        "astarlab/agents/hyperparams/td3.yml",
        "astarlab/evaluation/suite_files/quick.yaml",
        "astarlab/evaluation/suite_files/crowd.yaml",
        "astarlab/evaluation/suite_files/paper.yaml",
        "astarlab/zoo.py",
        "astarlab/teleop.py",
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


@pytest.mark.slow
def test_wheel_in_a_clean_venv_runs_the_quick_suite(wheel_build, tmp_path):
    """``pip install 'astarlab[rl]'`` from the built wheel into a new venv (torch first, the CPU wheel the
    Makefile pins), then the quick suite's five agents for one episode each from outside the repo."""
    wheel, _ = wheel_build
    venv = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True, capture_output=True, timeout=300)
    py = venv / "bin" / "python"
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV", "PYTHONHOME")}
    for what in (["torch==2.13.0"], [f"{wheel}[rl]"]):
        out = subprocess.run([str(py), "-m", "pip", "install", "-q", *what], capture_output=True, text=True,
                             timeout=1200, env=env, cwd=tmp_path)
        assert out.returncode == 0, (what, out.stderr[-3000:])
    run = tmp_path / "run"
    run.mkdir()
    probe = subprocess.run(
        [str(py), "-c", "import astarlab, astarlab.agents.rl as rl, sysconfig; print(astarlab.__file__); "
         "print(rl.CHECKPOINT_DIR); print(sysconfig.get_paths()['purelib'])"],
        capture_output=True, text=True, timeout=300, env=env, cwd=run)
    assert probe.returncode == 0, probe.stderr
    file, checkpoints, purelib = probe.stdout.split()
    assert Path(file) == Path(purelib) / "astarlab" / "__init__.py"
    assert Path(purelib).is_relative_to(venv) and not Path(file).is_relative_to(ROOT)
    assert (Path(checkpoints) / "ppo_lab.zip").is_file()
    out = subprocess.run(
        [str(py), "-m", "astarlab.evaluate", "--suite", "quick", "--episodes", "1", "--workers", "1",
         "--no-plots", "--no-progress", "--out", "quick"],
        capture_output=True, text=True, timeout=1800, env=env, cwd=run)
    assert out.returncode == 0, out.stderr[-3000:]
    summary = (run / "quick" / "summary.md").read_text()
    for agent in ("improved_astar", "astar", "theta_star", "apf", "ppo"):
        assert f"| {agent} |" in summary, (agent, summary)
