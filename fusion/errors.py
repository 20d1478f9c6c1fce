"""Errors raised by the fusion package."""


class FusionConfigError(ValueError):
    """API or configuration misuse; the message names the argument, its value, what is allowed."""
