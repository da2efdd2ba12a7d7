"""The loading config's schema (pure Python: studies are checked before YADE starts).
Velocities in mm/s, lengths in mm; intervals and step counts are integers."""
from materials import schema
from materials.schema import integer, number, optional

SCHEMA = {
    "plate_velocity": number(0.0, 1000.0, lo_open=True),
    "max_displacement": number(0.0, 10.0, lo_open=True),
    "stop_fraction": number(0.0, 1.0, lo_open=True),
    "damping": number(0.0, 0.99),
    "dt_safety": number(0.0, 1.0, lo_open=True),
    "history_interval": integer(1, 10 ** 7),
    "max_steps": integer(1, 10 ** 9),
    "preload_steps": integer(0, 10 ** 7),
    "preload_ke_ratio": number(0.0, 1.0, lo_open=True),
    "vtk_interval": optional(integer(0, 10 ** 7)),   # 0 or absent: no VTK output
    "energy_interval": optional(integer(0, 10 ** 7)),   # 0 or absent: no energy balance (yade_scripts/model/energy.py)
    "fast_factor": optional(number(1.0, 10.0), 1.0),   # plate speed multiple until the first concrete crack
    "post_peak_travel": optional(number(0.0, 10.0), 0.0),   # mm past the peak to stop at (0: off)
    "history_interval_cracking": optional(integer(1, 10 ** 7)),   # history rows once cracking has begun
    "history_interval_post_peak": optional(integer(1, 10 ** 7)),   # ... and once the load has fallen from its peak
}


def validate_loading(d, source):
    return schema.check_fields(d, SCHEMA, str(source))
