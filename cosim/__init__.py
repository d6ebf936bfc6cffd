"""cosim: FMI co-simulation of 1-D blood flow in vessel networks with 0-D organ models.

Internal units are SI throughout (m, s, kg, Pa, m^2, m^3/s); conversion happens only where
data enters (scenario files) or leaves (reports).
"""

__version__ = "0.1.0"
