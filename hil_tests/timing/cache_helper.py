"""A helper module for the cache test: a function that a routine calls through a module."""


def total(samples):
    s = 0
    for x, _, _ in samples:
        s = s + x
    return s
