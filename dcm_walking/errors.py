"""Exceptions of the project's own."""


class ConfigError(Exception):
    """A configuration the node cannot start with: a bad params file, an unknown key, a wrong
    type, a value outside its documented range. str(e) is one line naming the node and the key
    (and the file where it is known). Separate from ValueError, which stays a programming error
    or a bad input at run time, so a bug is never reported as "bad parameters"."""
