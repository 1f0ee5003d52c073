"""Stage 3: the SLiM location belief, a CRF particle filter over target and landmark locations.

Input: relation marginals B(R_ij) (stage 2), the views' observations (detections and the
effective region E), rooms and free space. Output: M weighted particles per object
(:class:`ObjectParticles`) with summaries for the view planner.

Pipeline order: :func:`initialize_beliefs` -> :func:`update_beliefs` (or :class:`LocationBelief`)
-> summaries (``mean``, ``covariance``, ``mass_in``, ``effective_sample_size``).
"""

from slim_fg.location_belief.config import (
    ContextConfig,
    InitConfig,
    MeasurementConfig,
    ParticleFilterConfig,
    PredictionConfig,
    ReinvigorationConfig,
)
from slim_fg.location_belief.particle_filter import (
    BeliefEnvironment,
    BeliefUpdate,
    DictRelationBeliefs,
    LocationBelief,
    RelationBeliefs,
    filter_step,
    neighbourhoods,
    update_beliefs,
)
from slim_fg.location_belief.particles import (
    FreeSpaceSampler,
    ObjectParticles,
    ObjectSpec,
    Region,
    RoomRegion,
    free_space_sampler,
    initialize_beliefs,
)
from slim_fg.location_belief.resampling import (
    multinomial_resample,
    resample,
    stratified_resample,
    systematic_resample,
)

__all__ = [
    "BeliefEnvironment",
    "BeliefUpdate",
    "ContextConfig",
    "DictRelationBeliefs",
    "FreeSpaceSampler",
    "InitConfig",
    "LocationBelief",
    "MeasurementConfig",
    "ObjectParticles",
    "ObjectSpec",
    "ParticleFilterConfig",
    "PredictionConfig",
    "Region",
    "ReinvigorationConfig",
    "RelationBeliefs",
    "RoomRegion",
    "filter_step",
    "free_space_sampler",
    "initialize_beliefs",
    "multinomial_resample",
    "neighbourhoods",
    "resample",
    "stratified_resample",
    "systematic_resample",
    "update_beliefs",
]
