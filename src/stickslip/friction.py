"""The friction laws of a contact (``from stickslip.friction import Coulomb``).

The laws live in ``stickslip.core.friction``; this module is their public name.
"""

from .core.friction import Coulomb, FrictionLaw

__all__ = ["Coulomb", "FrictionLaw"]
