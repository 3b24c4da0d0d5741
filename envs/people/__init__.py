"""The people of the simulated lab (Helbing & Molnar's social force model and what drives it).

* :mod:`.params` -- :class:`SocialForceParams` and the packed parameter layout (``P_*``);
* :mod:`.model` -- the compiled social force step and the packed per-person layout
  (``HS_*`` / ``HI_*`` columns);
* :mod:`.router` -- :class:`PeopleRouter`, the people's own cost-map A* and string pulling;
* :mod:`.crowd` -- :class:`Crowd`, the people's state in a world and their per-step behaviour
  (finished routes, stuck people: detours, stepping aside, turning round);
* :mod:`.spawn` -- placing people and drawing their routes for the scenarios.
"""

from __future__ import annotations

from .model import min_wall_clearance, project_out_all, social_force_step
from .params import SocialForceParams
from .router import PeopleRouter, people_router

__all__ = [
    "PeopleRouter",
    "SocialForceParams",
    "min_wall_clearance",
    "people_router",
    "project_out_all",
    "social_force_step",
]
