"""An attribute computed on first access and then kept (a leaf module).

``functools.cached_property`` does the same, but in Python 3.11 it takes a lock on every
first access (~1 us); the objects that methods/direct.py builds around the C kernel's
answer (a stance, its polygon) have several such attributes that most callers never read,
so they use this lock-free descriptor (the GIL makes the store atomic; two threads that
race compute the same value twice).
"""
from __future__ import annotations


class lazy:  # noqa: N801 - used as a decorator, like functools.cached_property
    """``@lazy`` on a method: the attribute is ``method(self)``, stored in the instance's
    ``__dict__`` on first access (so it works on frozen dataclasses, whose ``__setattr__``
    raises, and the instance then reads it like a plain attribute)."""

    def __init__(self, compute):
        self.compute = compute
        self.name = compute.__name__
        self.__doc__ = compute.__doc__

    def __set_name__(self, owner, name: str) -> None:
        self.name = name

    def __get__(self, instance, owner=None):
        if instance is None:
            return self
        value = self.compute(instance)
        instance.__dict__[self.name] = value
        return value
