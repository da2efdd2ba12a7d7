"""Pure numbers of the determination and the diagnosis: numpy and SciPy on arrays, testable with a
hand-made input; never imports yade_scripts, inverse.runs or a results folder."""
