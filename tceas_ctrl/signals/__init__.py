"""Pure signal generators: reference trajectories (and, later, the road)."""

from .reference import (CallableReference, PositioningReference, ReferenceSignal,
                        SampledReference, ServoReference, as_reference)

__all__ = ["ReferenceSignal", "PositioningReference", "ServoReference", "SampledReference",
           "CallableReference", "as_reference"]
