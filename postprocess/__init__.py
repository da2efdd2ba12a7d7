"""Figures, reports, reference replay and gap diagnosis; reads files only, never imports YADE."""
