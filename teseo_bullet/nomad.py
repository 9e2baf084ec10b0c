"""The Nomad 200's size as the whole package uses it (SPEC §2; urdf/nomad200.urdf agrees, tested)."""

from __future__ import annotations

#: Radius of the base, m (a 0.46 m diameter): the planner's disc, the reflexes' lanes, the
#: worlds' start and goal clearance, the URDF's collision cylinder.
ROBOT_RADIUS_M = 0.23
