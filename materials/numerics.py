"""The Table 1 composition's numerics (materials/numerics.json): one schema, one loader."""
from pathlib import Path

from materials import schema
from materials.schema import integer, number

FILE = Path(__file__).resolve().parent / "numerics.json"
SCHEMA = {
    "sweep_interval": integer(1, 10 ** 6),
    "unwatch_fraction": number(0.0, 1.0, lo_open=True, hi_open=True),
    "near_rate_factor": number(1.0, 1000.0),
    "near_margin": number(0.0, 1.0, hi_open=True),
}


def load(path=FILE):
    return schema.load(path, SCHEMA)


def check(d, source):
    return schema.check_fields(d, SCHEMA, str(source))
