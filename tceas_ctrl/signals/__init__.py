"""Pure signal generators: reference trajectories, road profiles, teaching disturbances."""

from .disturbances import BandLimitedNoise, Pulse, Sinusoid, Step
from .reference import (CallableReference, PositioningReference, ReferenceSignal,
                        SampledReference, ServoReference, as_reference)
from .road import ISO8608_CLASSES, RoadProfile, iso8608_psd, iso8608_variance

__all__ = ["ReferenceSignal", "PositioningReference", "ServoReference", "SampledReference",
           "CallableReference", "as_reference", "RoadProfile", "ISO8608_CLASSES",
           "iso8608_psd", "iso8608_variance", "Sinusoid", "Step", "Pulse", "BandLimitedNoise"]
