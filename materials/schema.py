"""One loader and one way of declaring the fields of every input file (configs, material sets,
records, the effect library): each file is checked against its schema on load, before any run.

A schema is a dict field -> checker; `optional(checker, default)` marks a field that may be left
out. Keys starting with '_' are comments and are dropped. An unknown key is an error with a
did-you-mean. Every error is a ConfigError naming the file, the field and what is allowed.
`typed(name, schema)` is the schema's typed form, in which a checked config crosses modules."""
import copy
import dataclasses
import difflib
import json
import math
import re
from pathlib import Path

from materials.errors import ConfigError

SAFE_NAME = re.compile(r"^[A-Za-z0-9][A-Za-z0-9._-]{0,79}$")   # names that become folder or file names


class optional:
    """A field that may be left out; `default` is filled in (None: stays absent)."""

    def __init__(self, check, default=None):
        self.check, self.default = check, default


class NonFinite:
    """What a file's NaN, Infinity or -Infinity reads as: no checker accepts it, so the error
    names the field it stands in (Python's json would read them as floats)."""

    def __init__(self, token):
        self.token = token

    def __repr__(self):
        return self.token


def number(lo=None, hi=None, lo_open=False, hi_open=False):
    """A finite number in the interval (bounds None = unbounded)."""
    lo_b, hi_b = "(" if lo_open else "[", ")" if hi_open else "]"
    allowed = f"a finite number in {lo_b}{'-inf' if lo is None else lo}, {'inf' if hi is None else hi}{hi_b}"

    def check(v, src, field):
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            raise ConfigError(src, field, allowed, v)
        if (lo is not None and (v < lo or (lo_open and v == lo))) or (hi is not None and (v > hi or (hi_open and v == hi))):
            raise ConfigError(src, field, allowed, v)
        return float(v)
    return check


def integer(lo=None, hi=None):
    allowed = f"an integer in [{'-inf' if lo is None else lo}, {'inf' if hi is None else hi}]"

    def check(v, src, field):
        if isinstance(v, bool) or not isinstance(v, int) or (lo is not None and v < lo) or (hi is not None and v > hi):
            raise ConfigError(src, field, allowed, v)
        return v
    return check


def text(choices=None):
    def check(v, src, field):
        if not isinstance(v, str) or not v or (choices is not None and v not in choices):
            raise ConfigError(src, field, f"one of {list(choices)}" if choices else "a non-empty string", v)
        return v
    return check


def safe_name(v, src, field):
    """A name that becomes part of a path: letters, digits, '.', '_', '-', no '..'."""
    if not isinstance(v, str) or not SAFE_NAME.match(v) or ".." in v:
        raise ConfigError(src, field, "a plain name (letters, digits, '.', '_', '-'; at most 80; no '..')", v)
    return v


def flag(v, src, field):
    if not isinstance(v, bool):
        raise ConfigError(src, field, "true or false", v)
    return v


def anything(v, src, field):
    return v


def nullable(check):
    """null, or what `check` allows."""
    def inner(v, src, field):
        return None if v is None else check(v, src, field)
    return inner


def list_of(item, min_len=0, max_len=None, distinct=False):
    def check(v, src, field):
        n = f"{min_len}" + (f" to {max_len}" if max_len is not None else " or more")
        if not isinstance(v, list) or len(v) < min_len or (max_len is not None and len(v) > max_len):
            raise ConfigError(src, field, f"a list of {n} items", v)
        out = [item(x, src, f"{field}[{j}]") for j, x in enumerate(v)]
        if distinct and len(set(map(json.dumps, out))) != len(out):
            raise ConfigError(src, field, "a list without repeated items", v)
        return out
    return check


def obj(fields):
    """A JSON object with exactly these fields (optional ones may be left out)."""
    def check(v, src, field):
        return check_fields(v, fields, src, field)
    return check


def map_of(key, value):
    """An object of any keys (each checked by `key`) to values checked by `value`."""
    def check(v, src, field):
        if not isinstance(v, dict):
            raise ConfigError(src, field, "a JSON object", type(v).__name__)
        return {key(k, src, f"{field}.{k}"): value(x, src, f"{field}.{k}") for k, x in v.items() if not k.startswith("_")}
    return check


def check_fields(data, fields, source, prefix=""):
    """`data` checked against the schema `fields`: unknown keys refused, optional defaults filled in."""
    where = prefix or "<root>"
    if not isinstance(data, dict):
        raise ConfigError(source, where, "a JSON object", type(data).__name__)
    name = (lambda f: f"{prefix}.{f}") if prefix else (lambda f: f)
    for k in data:
        if not k.startswith("_") and k not in fields:
            near = difflib.get_close_matches(k, list(fields), n=1, cutoff=0.6)
            hint = f"; did you mean '{near[0]}'?" if near else ""
            raise ConfigError(source, name(k), f"a known field (unknown key{hint} known: {sorted(fields)})")
    out = {}
    for f, spec in fields.items():
        if isinstance(spec, optional):
            if f in data:
                out[f] = spec.check(data[f], source, name(f))
            elif spec.default is not None:
                out[f] = spec.default
        elif f not in data:
            raise ConfigError(source, name(f), "present (missing)")
        else:
            out[f] = spec(data[f], source, name(f))
    return out


class Typed:
    """A checked config as a frozen object: one attribute per schema field (None where an optional
    field without default was left out; nested objects stay the checked dicts)."""

    @classmethod
    def of(cls, checked):
        names = [f.name for f in dataclasses.fields(cls) if f.name != "absent"]
        return cls(**{f: checked.get(f) for f in names}, absent=frozenset(f for f in names if f not in checked))

    def as_dict(self):
        """The checked dict it was made of (fields left out stay out)."""
        return {f.name: getattr(self, f.name) for f in dataclasses.fields(self)
                if f.name != "absent" and f.name not in self.absent}

    def replace(self, **changes):
        return dataclasses.replace(self, **changes, absent=self.absent - set(changes))


def typed(name, fields):
    """The typed form of the schema `fields`: a frozen dataclass (Typed) whose `of` takes what
    check_fields returned."""
    return dataclasses.make_dataclass(name, [(f, object) for f in fields] + [("absent", frozenset)],
                                      bases=(Typed,), frozen=True)


def read_json(path):
    """The JSON content of a file, with a ConfigError for a missing or malformed file (NaN and
    Infinity read as NonFinite, which every checker refuses)."""
    path = Path(path)
    try:
        return json.loads(path.read_text(), parse_constant=NonFinite)
    except (OSError, UnicodeDecodeError) as e:
        raise ConfigError(path, "<file>", f"a readable JSON file ({e.__class__.__name__}: {e})") from None
    except json.JSONDecodeError as e:
        raise ConfigError(path, "<file>", f"valid JSON ({e.msg} at line {e.lineno})") from None


def load(path, fields):
    """Read a JSON file and check it against its schema: the one loader of every input file."""
    return check_fields(read_json(path), fields, str(path))


_ONCE = {}


def _content(path):
    try:
        return Path(path).read_bytes()
    except OSError:
        return None   # the loader names the missing file


def once_per_content(load_checked, path, depends_on=()):
    """load_checked(path), computed once per content of `path` and of the files it also reads
    (depends_on), handed out as a copy: a slow check is not redone on every read, and a file that
    changed is read again (its content is the key: two writes within one clock tick differ too).
    An error is not kept, so it is raised again on the next read."""
    key = (load_checked, *((str(p), _content(p)) for p in (path, *depends_on)))
    if key not in _ONCE:
        if len(_ONCE) >= 16:
            _ONCE.clear()
        _ONCE[key] = load_checked(path)
    return copy.deepcopy(_ONCE[key])
