"""The pymunk adapter (:mod:`astarlab.envs.physics`): the version check and the private symbols.

If this file fails, the installed pymunk is outside the range the env was checked
against: the message names the installed version and the supported range.
"""

from __future__ import annotations

import types

import pymunk
import pytest

from astarlab.envs import physics


def test_installed_pymunk_is_supported():
    try:
        lib = physics.check_pymunk()
    except ImportError as exc:  # pragma: no cover - only on an incompatible pymunk
        pytest.fail(f"installed pymunk {pymunk.version} is not supported: {exc}")
    for name in physics.LIB_FUNCTIONS:
        assert hasattr(lib, name)


@pytest.mark.parametrize("version", ["6.9.0", "8.0.0", "10.1", "garbage"])
def test_unsupported_version_names_installed_version_and_range(monkeypatch, version):
    monkeypatch.setattr(pymunk, "version", version)
    with pytest.raises(ImportError) as err:
        physics.check_pymunk(pymunk)
    msg = str(err.value)
    assert version in msg
    assert physics.SUPPORTED_TEXT in msg
    assert "7.4.0" in msg  # what the adapter was checked against


def test_missing_private_symbols_are_named():
    fake = types.ModuleType("fakemunk")
    fake.version = "7.4.0"

    class Body:  # no ._body
        KINEMATIC = 1

        def __init__(self, body_type=None):
            pass

    fake.Body = Body
    with pytest.raises(ImportError) as err:
        physics.check_pymunk(fake)
    msg = str(err.value)
    assert "pymunk._chipmunk_cffi.lib" in msg and "Body._body" in msg
    assert "7.4.0" in msg and physics.SUPPORTED_TEXT in msg


def test_adapter_matches_the_public_properties():
    body = pymunk.Body(1.0, 1.0)
    physics.set_velocity(body, (0.25, -1.5))
    assert tuple(body.velocity) == (0.25, -1.5)
    v = physics.get_velocity(body)
    assert (v.x, v.y) == (0.25, -1.5)
    body.angle = 0.7
    assert physics.get_angle(body) == body.angle


def test_world_imports_nothing_private_from_pymunk():
    from pathlib import Path

    src = (Path(physics.__file__).parent / "world.py").read_text()
    assert "_chipmunk_cffi" not in src and "._body" not in src
