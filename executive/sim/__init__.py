"""The simulated cell and the robot's models: PyBullet world (the only ``import pybullet``),
generated scene URDFs, the Pinocchio model the controllers use, and the plant mismatch.

Import the modules themselves (``executive.sim.world``, ``executive.sim.model`` …): this
package's face imports nothing, so that a model-only user never loads the simulator.
"""
