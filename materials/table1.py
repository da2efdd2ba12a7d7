"""Names of the link states and events of the paper's Table 1 (shared by the YADE law and the
independent numpy reference, which share nothing else)."""
INTACT, CRACKED, SEPARATED = 0, 1, 2
CRACK_SLIDE = "crack_slide"            # before failure, compression: Fs > C + mu Fn -> Fs = mu Fn
CRACK_SEPARATION = "crack_separation"  # before failure, tension: Fs > C -> Fn = Fs = 0
TENSION_CUTOFF = "tension_cutoff"      # pure tension beyond the link's capacity T
SEPARATION = "separation"              # after failure: L > L_ut -> link gone
STEEL_YIELD = "steel_yield"
STEEL_RUPTURE = "steel_rupture"
CONCRETE_MODES = (CRACK_SLIDE, CRACK_SEPARATION, TENSION_CUTOFF, SEPARATION)
ALL_MODES = CONCRETE_MODES + (STEEL_YIELD, STEEL_RUPTURE)
