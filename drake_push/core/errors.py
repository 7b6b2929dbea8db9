"""Errors that the CLI reports as one line with exit code 2."""



class InputError(ValueError):
    """Bad user input: a malformed scenario, an unknown name, NaN, ...

    The message names the problem (and the file and field where there is one);
    the CLI prints it on one line and exits with code 2.
    """


class CacheWarning(UserWarning):
    """A cache that cannot be used (its root is a file, or cannot be written): the work goes on,
    built in memory; the CLI prints it as one line ``drake-push: warning: ...``."""
