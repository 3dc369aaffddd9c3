"""Exceptions the command line turns into one clear line and an exit code."""


class InputError(ValueError):
    """Bad user input (config, material or checkpoint file). The CLI exits with code 2."""


class NumericalError(RuntimeError):
    """A numerical blow-up (non-finite field, temperature outside the property tables).

    The CLI exits with code 3; the last good checkpoint is kept.
    """
