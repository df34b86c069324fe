"""trainss: lateral dynamics of trains and train-like chains of rigid bodies in confined flow.

The model is the lumped-parameter Timoshenko-beam (LTB) train of Sakuma,
Paidoussis & Price (2008). ``trainss.__all__`` is what users call: the trains,
their models and python-control plants, the analyses with their results, and
the errors. Everything else (solver internals, constants, the reproduction
harness, the figures) stays importable from its module: ``trainss.solvers``,
``trainss.statespace``, ``trainss.plots``, ``trainss.harness``, ...
"""

from .active import ActiveDesign, Hardware, design_active, simulate_schedule
from .buffeting import (
    BuffetingForce,
    BuffetingResponse,
    BuffetingSimulation,
    ComfortQuadrature,
    buffeting_forces,
    buffeting_response,
    comfort_quadrature,
    default_positions,
    force_csd,
    response_csd,
    simulate_buffeting,
)
from .comfort import (
    LateralComfort,
    SpectralLateralComfort,
    apply_weighting,
    en12299_comfort_class,
    en12299_lateral_comfort,
    en12299_lateral_comfort_from_psd,
    frequency_weighting,
    sperling_comfort_class,
    sperling_lateral_factor,
    sperling_wz,
    sperling_wz_sinusoid,
    wd_weighting,
    weighted_rms_from_psd,
    weighted_rms_from_signal,
    weighting_gain,
    weighting_response,
)
from .design import (
    DamperDesign,
    DamperProblem,
    ParetoFront,
    Verification,
    damper_locus,
    damper_problem,
    design_band,
    design_dampers,
    pareto_front,
    verify_design,
)
from .errors import DesignError, InputError, InputTypeError, RunError, TooLargeError
from .forcing import ForceAmplitudes, TravellingForce, force_amplitudes, force_zero_wavelengths, generalized_forces
from .lti import LTIResponse, lti_response
from .model import SpeedModel, TrainMatrices, assemble, first_order, speed_model
from .norms import h2_norm
from .parameter_sets import paper_k0, preset, presets
from .parameters import BogieTrainParameters, DimensionlessGroups, TrainParameters, UnknownParameterError
from .response import (
    CriticalSpeeds as CriticalSpeeds,
    ModeShapes,
    ResonanceSpeeds,
    ResonanceSweep,
    SteadyState,
    Transmission,
    critical_speeds as critical_speeds,
    resonance_speeds,
    resonance_sweep,
    simulate,
    steady_state,
    transmission,
)
from .ride import RideResponse, ride_response
from .stability import EigenLoci, Modes, Onset, eigen_loci, first_onset, modes, onsets
from .statespace import PlantScale, plant, plants
from .sweep import stability_map
from .track import TrackIrregularity
from .waves import Band, Bands, Dispersion, WaveLoci, Wavenumbers, WaveOnset, bands, dispersion, wave_loci, wavenumbers

__all__ = [
    # errors
    "InputError", "InputTypeError", "TooLargeError", "RunError", "UnknownParameterError", "DesignError",
    # trains
    "TrainParameters", "BogieTrainParameters", "DimensionlessGroups", "preset", "presets", "paper_k0",
    # models and plants
    "assemble", "TrainMatrices", "speed_model", "SpeedModel", "first_order", "plant", "plants", "PlantScale",
    "h2_norm",
    # the finite train's eigenvalues and stability
    "modes", "Modes", "eigen_loci", "EigenLoci", "onsets", "first_onset", "Onset", "stability_map",
    # the infinite train's waves
    "dispersion", "Dispersion", "bands", "Bands", "Band", "wavenumbers", "Wavenumbers", "wave_loci", "WaveLoci",
    "WaveOnset",
    # the travelling force and the responses to it
    "TravellingForce", "generalized_forces", "force_amplitudes", "ForceAmplitudes", "force_zero_wavelengths",
    "steady_state", "SteadyState", "ModeShapes", "transmission", "Transmission", "simulate", "resonance_sweep",
    "ResonanceSweep", "resonance_speeds", "ResonanceSpeeds",
    # ride comfort
    "frequency_weighting", "wd_weighting", "weighting_gain", "weighting_response", "apply_weighting",
    "weighted_rms_from_psd", "weighted_rms_from_signal", "en12299_lateral_comfort", "LateralComfort",
    "en12299_lateral_comfort_from_psd", "SpectralLateralComfort", "en12299_comfort_class", "sperling_wz",
    "sperling_wz_sinusoid", "sperling_lateral_factor", "sperling_comfort_class",
    # random buffeting
    "BuffetingForce", "buffeting_forces", "force_csd", "response_csd", "buffeting_response", "BuffetingResponse",
    "simulate_buffeting", "BuffetingSimulation", "default_positions", "comfort_quadrature", "ComfortQuadrature",
    "lti_response", "LTIResponse",
    # the track and the random response to any set of independent sources
    "TrackIrregularity", "ride_response", "RideResponse",
    # damper design and active suspension
    "damper_problem", "DamperProblem", "design_dampers", "DamperDesign", "verify_design", "Verification",
    "pareto_front", "ParetoFront", "damper_locus", "design_band", "design_active", "ActiveDesign", "Hardware",
    "simulate_schedule",
]
# `critical_speeds` and `CriticalSpeeds` (imported above) are the first names of `resonance_speeds` and
# `ResonanceSpeeds`, kept as aliases outside `__all__`: in trainss a critical speed is an onset.

__version__ = "0.1.0"
