"""Runs: configs into cases (cases, specimen, loading), the sweep runner (study), the resolution
study and the calibration. Only its model/ sub-package imports YADE; the rest starts YADE only
through case processes and the model's commands. The determination and the diagnosis are in
inverse/, the layer above."""
