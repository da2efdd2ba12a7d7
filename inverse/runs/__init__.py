"""Which simulations the determination and the diagnosis need (effects applied to cases, the
effect library, the simulated tests, the blind and confounded validations), run on the study's
sweep runner and reused by config hash, and their files turned into inverse.numbers' arrays."""
