"""Which simulations the determination and the diagnosis need (effects applied to cases, the
effect library, the simulated tests, the blind and confounded validations), run on the study's
sweep runner and reused by config hash (or shipped, shipped_runs), and their files turned into
inverse.numbers' arrays. Each config is read once by its *_config loader into a typed object."""
