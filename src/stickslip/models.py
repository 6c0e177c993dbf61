"""Ready-made friction systems (``from stickslip.models import spring_block_chain``).

They live in ``stickslip.core.models``; this module is their public name.
"""

from .core.models import spring_block_chain

__all__ = ["spring_block_chain"]
