"""A plant Context kept in a system's cache, posed from one input port.

Drake keeps the plant Context that a kinematics block needs as a cache entry whose only prerequisite
is the input it is posed from (drake: differential_inverse_kinematics_integrator.cc), so the
kinematics is computed once per new input and nothing is stored on the system object.
"""

from __future__ import annotations

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import ValueProducer


class PlantContextValue:
    """Holds a plant Context in a cache entry's Value; copies clone the Context."""

    def __init__(self, context):
        self.context = context

    def __deepcopy__(self, memo):
        return PlantContextValue(self.context.Clone())


def declare_positions_cache(system, plant, model_instance, positions_port, *, state_port=False,
                            description: str = "plant_context"):
    """Declares on `system` a cache entry holding a Context of `plant` whose `model_instance`
    positions (or positions and velocities, when `state_port`) are the value of `positions_port`.
    `model_instance` may be a tuple of instances (positions only): the port then holds their
    positions one instance after the other.

    Returns the CacheEntry; `entry.Eval(context).context` is the posed plant Context.
    """

    instances = (tuple(model_instance) if isinstance(model_instance, (list, tuple))
                 else (model_instance,))
    splits = np.cumsum([plant.num_positions(i) for i in instances])[:-1]

    def calc(context, value):
        plant_context = value.get_mutable_value().context
        x = positions_port.Eval(context)
        if state_port:
            plant.SetPositionsAndVelocities(plant_context, model_instance, x)
        elif len(instances) == 1:
            plant.SetPositions(plant_context, instances[0], x)
        else:
            for instance, x_i in zip(instances, np.split(x, splits)):
                plant.SetPositions(plant_context, instance, x_i)

    return system.DeclareCacheEntry(
        description,
        ValueProducer(allocate=lambda: AbstractValue.Make(
            PlantContextValue(plant.CreateDefaultContext())), calc=calc),
        {positions_port.ticket()})
