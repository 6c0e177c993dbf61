"""The friction laws of a contact (``from stickslip.friction import Coulomb, Stribeck``).

The laws live in ``stickslip.core.friction``; this module is their public name.
"""

from .core.friction import Coulomb, Custom, FrictionLaw, Rational, Stribeck

__all__ = ["Coulomb", "Stribeck", "Rational", "Custom", "FrictionLaw"]
