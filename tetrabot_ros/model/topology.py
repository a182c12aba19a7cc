"""
The robot's topology: four limbs of three muscles each, and the roles limbs play in a gait.

Limbs and muscles are counted from 1 in names (``L2M3``, the paper's j and i, Sec. II)
and indexed from 0 in arrays; a pressure array is in physical order, limb 1 muscles
1..3, then limb 2, and so on: index ``3 * (limb - 1) + (muscle - 1)``.
"""

from __future__ import annotations

#: Limbs (soft modules) of the tetrahedron.
LIMBS = 4

#: Muscles (McKibben PMAs) per limb.
MUSCLES = 3

#: Pressure channels, one per muscle.
CHANNELS = LIMBS * MUSCLES

#: Roles in a gait, indexed 0..3: the body limb on top, then the three on the ground.
ROLES = ('body', 'front', 'left', 'right')


def channel_index(limb: int, muscle: int) -> int:
    """Return the physical index of (limb, muscle), both counted from 1."""
    return MUSCLES * (limb - 1) + (muscle - 1)


def channel_name(index: int) -> str:
    """Return the name of physical channel ``index``, e.g. ``L2M3``."""
    limb, muscle = divmod(index, MUSCLES)
    return f'L{limb + 1}M{muscle + 1}'
