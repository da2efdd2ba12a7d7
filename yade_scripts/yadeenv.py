"""Import YADE as a module from Debian's /usr/bin/python3 (its dist-packages link is broken)."""
import glob
import sys

YADE_VERSION_REQUIRED = "2023.02a"


def yade_py_dir():
    hits = sorted(glob.glob("/usr/lib/*/yade-double/py")) or sorted(glob.glob("/usr/lib/*/yade*/py"))
    if not hits:
        raise RuntimeError("YADE's py folder not found under /usr/lib/*/yade*/py: run `make setup` "
                           "(installs Debian's yade package)")
    return hits[0]


def load():
    """Return the yade module, importing it once; quiet about its banner."""
    if "yade" not in sys.modules:
        sys.path.insert(0, yade_py_dir())
    import yade  # noqa: E402
    import yade.config
    if yade.config.version != YADE_VERSION_REQUIRED:
        raise RuntimeError(f"YADE {YADE_VERSION_REQUIRED} required, found {yade.config.version}")
    return yade


def version():
    load()
    import yade.config
    return yade.config.version
