"""Everything that runs inside YADE. Only this package imports YADE."""
