"""The robot's URDF and its generator, shipped as package data (``executive.assets``).

``pyproject.toml`` maps this folder into the package, so :data:`executive.robot.ROBOT_URDF`
resolves through :mod:`importlib.resources` from a wheel as well as from an editable install.
"""
