"""The loading config's schema and its validation (pure Python: studies are checked before YADE starts)."""
from materials.errors import ConfigError, require_number

LOADING_FIELDS = {  # field: (lo, hi, lo_open)
    "plate_velocity": (0.0, None, True), "max_displacement": (0.0, None, True), "stop_fraction": (0.0, 1.0, True),
    "damping": (0.0, 0.99, False), "dt_safety": (0.0, 1.0, True), "sweep_interval": (1, 10 ** 6, False),
    "history_interval": (1, 10 ** 7, False), "max_steps": (1, 10 ** 9, False),
    "preload_steps": (0, 10 ** 7, False),
    "preload_ke_ratio": (0.0, 1.0, True)}


OPTIONAL_FIELDS = {"vtk_interval": (0, 10 ** 7, False)}   # 0 or absent: no VTK output


def validate_loading(d, source):
    for f, (lo, hi, lo_open) in LOADING_FIELDS.items():
        if f not in d:
            raise ConfigError(source, f, "present (missing)")
        require_number(source, f, d[f], lo, hi, lo_open)
    for f, (lo, hi, lo_open) in OPTIONAL_FIELDS.items():
        if f in d:
            require_number(source, f, d[f], lo, hi, lo_open)
    return d
