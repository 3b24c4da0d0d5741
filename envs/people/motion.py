"""One control step of a world's people: the social force model or ORCA (``human_policy``).

:func:`move_people` is what :meth:`World.step <astarlab.envs.world.World.step>` calls: it advances
the people of ``world.crowd`` by ``dt`` with :func:`~.model.social_force_step` or
:func:`~.orca.orca_people_step` (as many integration steps as
:func:`~.model.integration_steps` asks for) and gives their kinematic pymunk bodies the step's
mean velocity, so pymunk carries them from the old to the new position (to rounding, ~1e-15 m)
while the robot meets them.
"""

from __future__ import annotations

from ...planners.checks import check_choice
from ..physics import set_velocity
from . import model, orca
from .orca import OrcaParams

__all__ = ["HUMAN_POLICIES", "move_people", "people_policy"]

#: the values of the world's ``human_policy``
HUMAN_POLICIES = ("social_force", "orca")


def people_policy(human_policy: str, orca) -> tuple[str, OrcaParams, object]:
    """``(human_policy, OrcaParams, packed)`` checked: ``ValueError`` for an unknown policy or a bad
    ORCA parameter (``orca``: ``None``, a dict of overrides or :class:`~.orca.OrcaParams`)."""
    check_choice("human_policy", human_policy, HUMAN_POLICIES, what="human policies")
    params = OrcaParams.from_any(orca)
    params.validate()
    return human_policy, params, params.packed()


def move_people(world, dt: float):
    """Advance ``world``'s people by ``dt``; ``(motion, events)`` of :func:`~.model.social_force_step`."""
    crowd = world.crowd
    if not world.human_bodies:
        return world.no_motion, 0
    x, y, _ = world.robot_pose
    nsub = model.integration_steps(crowd.hs, dt, world.human_substeps, world.social_force)
    walls = (world.rects, world.bins.start, world.bins.items, world.bins.geom)
    if world.human_policy == "orca":
        robot = world.orca_robot_state()
        motion, nfin = orca.orca_people_step(
            crowd.hs, crowd.hi, crowd.route_pts, world.time, dt, nsub, world.sf_packed, world.orca_packed,
            robot, *walls, *world.orca_obstacles,
        )
    else:
        motion, nfin = model.social_force_step(
            crowd.hs, crowd.hi, crowd.route_pts, world.time, dt, nsub, world.sf_packed, x, y,
            world.robot_radius, *walls,
        )
    for hb, (_, _, vx, vy) in zip(world.human_bodies, motion.tolist()):
        set_velocity(hb, (vx, vy))
    return motion, nfin
