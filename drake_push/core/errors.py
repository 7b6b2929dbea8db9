"""Errors that the CLI reports as one line with exit code 2."""



class InputError(ValueError):
    """Bad user input: a malformed scenario, an unknown name, NaN, ...

    The message names the problem (and the file and field where there is one);
    the CLI prints it on one line and exits with code 2.
    """
