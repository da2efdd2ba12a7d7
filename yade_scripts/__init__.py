"""Runs: configs into cases (cases, specimen, loading, effects), the sweep runner (study), the
determination, the diagnosis and the resolution study. Only its model/ sub-package imports YADE;
the rest starts YADE only through case processes and the model's commands."""
