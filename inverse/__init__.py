"""The inverse tools: the determination of link parameters from a record and the sim-to-real gap
diagnosis. numbers/ holds their pure numbers (arrays and small dicts in, decisions, intervals and
scores out; no YADE, no files, no runs); runs/ decides which cases to simulate, reuses them by
hash and turns their files into those arrays; pages/ writes their reports. The commands are
diagnose.py and determine.py. Layers: materials -> postprocess -> yade_scripts -> inverse."""
