"""Where the code of each node of the graph lives (``rlv_common.topics.GRAPH_NODES``).

One table for the launcher (one process per node, ``python -m module``) and the composed
mode (every node class in one process). The observer nodes take the observer kind
(``seso`` | ``steso``) as their first argument and serve the loop
``rlv_common.topics.OBSERVER_LOOPS[name]`` (ROS parameter ``loop``).
"""
from collections import namedtuple

from rlv_common import topics

NodeCode = namedtuple('NodeCode', 'module class_name')

NODE_CODE = {
    topics.PLANT: NodeCode('rlv_dynamics.plant_node', 'PlantNode'),
    topics.GUIDANCE: NodeCode('rlv_guidance.guidance_node', 'GuidanceNode'),
    topics.OUTER_OBSERVER: NodeCode('rlv_observer.observer_node', 'ObserverNode'),
    topics.INNER_OBSERVER: NodeCode('rlv_observer.observer_node', 'ObserverNode'),
    topics.OUTER_CONTROLLER: NodeCode('rlv_controller.outer_controller_node',
                                      'OuterControllerNode'),
    topics.INNER_CONTROLLER: NodeCode('rlv_controller.inner_controller_node',
                                      'InnerControllerNode'),
    topics.MONITOR: NodeCode('rlv_bringup.monitor_node', 'MonitorNode'),
}
