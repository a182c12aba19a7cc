"""The backend interface every regulator backend implements, and its errors."""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import ClassVar, Dict, Optional, TYPE_CHECKING

import numpy.typing as npt

if TYPE_CHECKING:
    from .channels import ChannelMap
    from ..model.kinematics import FloatArray


class BackendError(RuntimeError):
    """A write or read failed; the link may still recover."""


class LinkLost(BackendError):
    """The backend can no longer confirm that the regulators hear it."""


class BackendUnavailable(RuntimeError):
    """The backend cannot start: missing library, driver, device or bad option."""


@dataclass(frozen=True)
class Option:
    """A backend option: its default (which fixes its type), what it means and its unit."""

    default: object
    description: str
    unit: str = ''


class Backend(ABC):
    """
    Twelve regulator setpoints out, optionally twelve measured pressures back.

    Subclasses set ``name`` and ``options`` and open their resources in
    ``__init__`` (raising BackendUnavailable when they cannot); every array is
    in physical channel order and in pascals.
    """

    name: ClassVar[str] = ''
    options: ClassVar[Dict[str, Option]] = {}

    def __init__(self, channel_map: ChannelMap) -> None:
        """Keep ``channel_map``; subclasses open their hardware after calling this."""
        self.channel_map = channel_map

    @abstractmethod
    def write(self, pressures_pa: npt.ArrayLike) -> None:
        """Send 12 finite setpoints; raise BackendError (or LinkLost) on failure."""

    def read(self) -> Optional[FloatArray]:
        """Return the 12 measured pressures, or None if this backend cannot measure."""
        return None

    def close(self) -> None:
        """Release the hardware; the setpoints last written stay on the regulators."""
