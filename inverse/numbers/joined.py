"""Joined effect names: 'prestress+reinforcement' is both effects at one magnitude, a set-up that
lacked two things at once."""
JOINED = "+"


def components(name):
    """The library effects a name stands for (a plain name is itself)."""
    return name.split(JOINED)
