"""What reads result files and plain arrays, never YADE and never yade_scripts or inverse: features
of a case, the study report and its figures, the numpy reference of Table 1, the ParaView writer,
the experiment records and the resolution study's summary."""
