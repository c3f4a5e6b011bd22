"""armsight: eyes for a desktop robot arm (Hiwonder JetArm, real or simulated)."""

__version__ = "0.1.0"
