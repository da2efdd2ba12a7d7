"""The simulator: every module that drives YADE (the rest of the package never imports YADE).

yadeenv loads YADE; scene builds an assembly; law is the Table 1 composition; plates the plate
friction; shear_test and tension_test run one case; single_link drives one link; check_law,
bench_law and calibrate are the commands that check, time and calibrate it."""
import os

# JCFpm appends its crack records to one file from every OpenMP thread, unlocked: several breaks in
# one step garble it. One thread, as the study runs each case, unless the caller chose a number.
# Set here, on the package's import, because OpenMP reads it once, when the first library that
# uses it loads (numpy's and scipy's imports can come before YADE's)
os.environ.setdefault("OMP_NUM_THREADS", "1")
