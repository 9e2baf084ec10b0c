"""Analysis: dataset → tables → figures, and the ``teseo-bullet report`` command.

``load`` opens datasets, ``transforms`` reduces their tables (pure DataFrame functions),
``maps`` computes generalisation maps from a controller snapshot and the probe grid,
``plots`` draws (each function returns a matplotlib Figure), ``figures`` composes the three per
figure, and ``report`` writes them all. See ``docs/analysis.md``. Nothing here imports pybullet;
submodules are imported on demand so that ``import teseo_bullet.analysis`` stays light.
"""
