"""Robot hands: each described once as data (`model.HandModel`), built into a URDF
(`builder`), driven through the one tendon model (`tendon`) and simulated by `hand.Hand`."""
