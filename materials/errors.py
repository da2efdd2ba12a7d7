"""One error type for bad input: it always names the file, the field and what is allowed."""


class ConfigError(ValueError):
    def __init__(self, source, field, allowed, got=None):
        self.source, self.field, self.allowed, self.got = str(source), field, allowed, got
        got_txt = "" if got is None else f" (got {got!r})"
        super().__init__(f"{self.source}: field '{field}' must be {allowed}{got_txt}")


def require_number(source, field, value, lo=None, hi=None, lo_open=False, hi_open=False):
    """Check one numeric field; the message states the allowed interval."""
    lo_b = "(" if lo_open else "["
    hi_b = ")" if hi_open else "]"
    allowed = f"a number in {lo_b}{'-inf' if lo is None else lo}, {'inf' if hi is None else hi}{hi_b}"
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ConfigError(source, field, allowed, value)
    if value != value:  # NaN
        raise ConfigError(source, field, allowed, value)
    if lo is not None and (value < lo or (lo_open and value == lo)):
        raise ConfigError(source, field, allowed, value)
    if hi is not None and (value > hi or (hi_open and value == hi)):
        raise ConfigError(source, field, allowed, value)
    return float(value)


def require_fields(source, data, fields):
    if not isinstance(data, dict):
        raise ConfigError(source, "<root>", "a JSON object", type(data).__name__)
    for f in fields:
        if f not in data:
            raise ConfigError(source, f, "present (missing)")
