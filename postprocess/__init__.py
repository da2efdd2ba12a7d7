"""What is computed from result files and plain arrays, never from YADE and never importing
yade_scripts: features of a case, the reports and figures, the numpy reference of Table 1, the
ParaView writer, and the statistics of the determination and the diagnosis (pure numbers)."""
