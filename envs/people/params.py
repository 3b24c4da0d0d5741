"""The social force parameters (:class:`SocialForceParams`) and their packed layout (``P_*``).

See :mod:`astarlab.envs.people.model` for the model they parameterise (Helbing & Molnar 1995).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, fields

import numpy as np

__all__ = ["N_PARAMS", "SocialForceParams", "params_from_any"]

# indices into the packed parameter vector
P_TAU, P_AH, P_BH, P_AW, P_BW, P_AR, P_BR = 0, 1, 2, 3, 4, 5, 6
P_CUT_H, P_CUT_W, P_C, P_COSPHI, P_VMAXF, P_WPTOL, P_ARRIVE, P_REACT = 7, 8, 9, 10, 11, 12, 13, 14
P_CUT_R, P_STEER, P_PASS, P_SLOW, P_STOP, P_STUCK_T, P_STUCK_D = 15, 16, 17, 18, 19, 20, 21
P_STEER_H, P_PASS_H = 22, 23
N_PARAMS = 24


def params_from_any(cls, value, what: str, arg: str):
    """A parameter dataclass ``cls`` from ``value``: ``None`` (defaults), an instance (copied) or a
    dict of field overrides. ``ValueError`` names unknown fields (``what``: the kind, as in "unknown
    ORCA parameter(s)") or a value of another type (``arg``: the argument's name)."""
    if value is None:
        return cls()
    if isinstance(value, cls):
        return cls(**asdict(value))
    if isinstance(value, dict):
        names = sorted(f.name for f in fields(cls))
        bad = sorted(set(value) - set(names))
        if bad:
            raise ValueError(f"unknown {what} parameter(s) {bad}; valid: {names}")
        return cls(**value)
    raise ValueError(f"{arg} must be None, a dict or {cls.__name__}, got {value!r}")


#: the fastest preferred speed a person may have, m/s (``human_speed``, ``HumanSpec.speed``);
#: sprinters peak near 12 m/s
MAX_HUMAN_SPEED = 10.0


#: parameters that must be >= 0 (``validate``; ``tau``, the ``b_*`` ranges, ``max_speed_factor`` and
#: ``waypoint_tolerance`` must be > 0, ``phi`` any finite angle)
_NON_NEGATIVE = (
    "a_human",
    "a_wall",
    "a_robot",
    "human_cutoff",
    "wall_cutoff",
    "robot_cutoff",
    "c_behind",
    "arrival_radius",
    "robot_steer_distance",
    "robot_pass_clearance",
    "robot_slow_distance",
    "robot_stop_distance",
    "human_steer_distance",
    "human_pass_clearance",
    "stuck_time",
    "stuck_progress",
    "yield_pause",
    "give_up_after",
)
#: the parameters among those that count events (whole numbers)
_COUNTS = ("give_up_after",)


@dataclass
class SocialForceParams:
    """Social force parameters (SI units, forces per unit mass, i.e. m/s^2).

    Attributes:
        tau: relaxation time of the goal attraction (s); HM95 uses 0.5 s.
        a_human, b_human: strength (m/s^2) and range (m) of person-person repulsion
            ``a exp((r_ij - d_ij)/b)``.
        a_wall, b_wall: same for walls (nearest point of each rectangle); short-ranged
            so that doors and corridors do not hold people up.
        a_robot, b_robot: same for the robot (used only when the world's
            ``humans_react_to_robot`` is on; no field-of-view discount).
        human_cutoff, wall_cutoff, robot_cutoff: surface distances (m) beyond which a
            person, a wall or the robot exerts no force.
        c_behind: weight of other people's forces from outside the field of view (HM95: 0.5).
        phi: half-angle of the field of view (rad; HM95: 100 deg).
        max_speed_factor: speed clamp as a multiple of the preferred speed (HM95: 1.3).
        waypoint_tolerance: distance (m) at which the next waypoint becomes the target.
        arrival_radius: within this distance of a route's final (non-looping) waypoint
            the desired speed decreases linearly to zero.
        robot_steer_distance: surface gap (m) within which a person steers around the
            robot (0 disables steering).
        robot_pass_clearance: the gap (m) a person steering around the robot aims to keep.
        robot_slow_distance, robot_stop_distance: a person walking towards the robot slows
            down linearly from the first surface gap (m) and stands at the second.
        human_steer_distance, human_pass_clearance: a person with another person in the
            lane ahead within the first surface gap (m) heads for the tangent of the circle of
            radius ``r_i + r_j + human_pass_clearance`` round them (0 disables it).
        stuck_time: seconds without ``stuck_progress`` metres of progress towards the
            current waypoint after which a walker is flagged stuck (0 disables it).
        stuck_progress: see ``stuck_time`` (m).
        yield_pause: seconds a person who stepped aside for someone waits there.
        give_up_after: from this consecutive stuck event on with the robot in its way, a person
            gives up the waypoint the robot keeps it from: it walks on to the first later
            waypoint of its route it can reach round the robot, or (a looping route) turns
            round at once instead of waiting out its patience. 0 (the default): never -- such a
            person keeps re-planning its way through the robot (see ``Crowd.reroute``).
    """

    tau: float = 0.5
    a_human: float = 2.0
    b_human: float = 0.3
    a_wall: float = 3.0
    b_wall: float = 0.1
    a_robot: float = 6.0
    b_robot: float = 0.4
    human_cutoff: float = 2.0
    wall_cutoff: float = 0.5
    robot_cutoff: float = 3.0
    c_behind: float = 0.5
    phi: float = math.radians(100.0)
    max_speed_factor: float = 1.3
    waypoint_tolerance: float = 0.4
    arrival_radius: float = 0.5
    robot_steer_distance: float = 2.5
    robot_pass_clearance: float = 0.35
    robot_slow_distance: float = 1.0
    robot_stop_distance: float = 0.25
    human_steer_distance: float = 1.0
    human_pass_clearance: float = 0.1
    stuck_time: float = 2.0
    stuck_progress: float = 0.1
    yield_pause: float = 2.0
    give_up_after: int = 0

    @classmethod
    def from_any(cls, value) -> SocialForceParams:
        """``None`` (defaults), a :class:`SocialForceParams` (copied), or a dict of field overrides."""
        return params_from_any(cls, value, "social force", "social_force")

    def validate(self) -> None:
        """Raise ``ValueError`` naming the first parameter that is not a finite number in its
        range (:func:`~astarlab.planners.checks.check_number`)."""
        from astarlab.planners.checks import check_number

        positive = ("tau", "b_human", "b_wall", "b_robot", "max_speed_factor", "waypoint_tolerance")
        for k, v in asdict(self).items():
            if k in positive:
                check_number(f"social force parameter {k!r}", v, minimum=0, strict=True)
            elif k in _NON_NEGATIVE:
                check_number(f"social force parameter {k!r}", v, minimum=0, integer=k in _COUNTS)
            else:
                check_number(f"social force parameter {k!r}", v)
        if not self.robot_slow_distance > self.robot_stop_distance:
            raise ValueError(
                f"social force parameter robot_slow_distance ({self.robot_slow_distance}) must exceed "
                f"robot_stop_distance ({self.robot_stop_distance})"
            )

    def packed(self, react_to_robot: bool) -> np.ndarray:
        p = np.zeros(N_PARAMS)
        p[P_TAU], p[P_AH], p[P_BH] = self.tau, self.a_human, self.b_human
        p[P_AW], p[P_BW], p[P_AR], p[P_BR] = self.a_wall, self.b_wall, self.a_robot, self.b_robot
        p[P_CUT_H], p[P_CUT_W], p[P_CUT_R] = self.human_cutoff, self.wall_cutoff, self.robot_cutoff
        p[P_C], p[P_COSPHI] = self.c_behind, math.cos(self.phi)
        p[P_VMAXF], p[P_WPTOL], p[P_ARRIVE] = (
            self.max_speed_factor,
            self.waypoint_tolerance,
            self.arrival_radius,
        )
        p[P_REACT] = 1.0 if react_to_robot else 0.0
        p[P_STEER], p[P_PASS] = self.robot_steer_distance, self.robot_pass_clearance
        p[P_SLOW], p[P_STOP] = self.robot_slow_distance, self.robot_stop_distance
        p[P_STUCK_T] = self.stuck_time if self.stuck_time > 0 else np.inf
        p[P_STUCK_D] = self.stuck_progress
        p[P_STEER_H], p[P_PASS_H] = self.human_steer_distance, self.human_pass_clearance
        return p
