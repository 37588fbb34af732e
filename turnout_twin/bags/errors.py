"""Errors of the bag layer."""
from __future__ import annotations


class BagError(Exception):
    """A bag cannot be read or written; the message names the bag and what is wrong."""
