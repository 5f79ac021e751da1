"""Benchmarks of the simulator (`devrobot.bench.sim`): figures measured through the real code
paths, returned as JSON-ready dicts. Nothing here is imported by the package itself."""
