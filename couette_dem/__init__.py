"""couette_dem: a sheared granular Couette cell in LIGGGHTS, torque statistics, fiber bundles.

Modules, one concern each:

- :mod:`couette_dem.scene.config`    scene file (TOML) -> typed, validated dataclasses
- :mod:`couette_dem.scene.derived`   quantities derived from a scene (time step, counts, periods)
- :mod:`couette_dem.geometry`  glued-bead plate layer and wall meshes
- :mod:`couette_dem.engine.deck`      LIGGGHTS input decks from templates (strict substitution)
- :mod:`couette_dem.engine.runner`    launching the engine (serial / MPI), progress, errors, resume
- :mod:`couette_dem.engine.readers`   pure functions reading engine output
- :mod:`couette_dem.analysis.storage`   the HDF5 trace schema
- :mod:`couette_dem.stats.fits`     shifted log-normal / Gaussian fits, model choice, bootstrap
- :mod:`couette_dem.analysis.torque.analyze`  reaction torque (eq. 1), slips, f_s, f_d, friction law (eq. 3)
- :mod:`couette_dem.fbm`       fiber bundle models (equal and random load sharing)
- :mod:`couette_dem.cli`       the ``couette-dem`` command
"""

__version__ = "0.1.0"
