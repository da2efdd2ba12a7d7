"""The simulator: every module that drives YADE (the rest of the package never imports YADE).

yadeenv loads YADE; scene builds an assembly; law is the Table 1 composition; plates the plate
friction; shear_test and tension_test run one case; single_link drives one link; check_law,
bench_law and calibrate are the commands that check, time and calibrate it."""
