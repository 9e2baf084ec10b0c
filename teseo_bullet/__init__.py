"""teseo_bullet — Millán & Torras's Teseo, a Nomad 200 that learns sensor-based navigation, in PyBullet.

Importing the package registers the Gymnasium environment ``teseo_bullet/Office-v0``
(the env module itself, and so pybullet, is imported only when the env is made).
"""

from __future__ import annotations

__version__ = "0.1.0"

ENV_ID = "teseo_bullet/Office-v0"
MAX_EPISODE_STEPS = 300  # SPEC §1: a trial is truncated after 300 decision steps


def _register() -> None:
    import gymnasium

    if ENV_ID not in gymnasium.registry:
        gymnasium.register(
            id=ENV_ID,
            entry_point="teseo_bullet.envs.office:OfficeEnv",
            max_episode_steps=MAX_EPISODE_STEPS,
        )


_register()

__all__ = ["ENV_ID", "MAX_EPISODE_STEPS", "__version__"]
