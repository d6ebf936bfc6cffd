"""Physics of the 1-D vessel model: blood and tube laws (pure functions, no solver state)."""

from cosim.physics.blood import Blood
from cosim.physics.tube_laws import ARTERY, VEIN, ArteryLaw, TubeLaw, VeinLaw

__all__ = ["Blood", "ArteryLaw", "VeinLaw", "TubeLaw", "ARTERY", "VEIN"]
