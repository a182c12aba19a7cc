"""The MuJoCo digital twin: the robot's limbs as hinge chains, driven by 12 pressures."""
