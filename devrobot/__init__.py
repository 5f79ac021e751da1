"""devrobot — developmental robotics in PyBullet.

An iCub-like torso with per-chip artificial skin, motor babbling that records yarpdatadumper
dumps, and (in later stages) the offline pipeline that turns dumps into datasets and models.
"""

__version__ = "0.1.0"
