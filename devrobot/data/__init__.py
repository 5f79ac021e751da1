"""The offline pipeline: synchronization, preprocessing, dataset build/validate (no pybullet)."""
