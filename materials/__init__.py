"""Paper facts, empirical strength relations and the mapping to link parameters (pure Python)."""
