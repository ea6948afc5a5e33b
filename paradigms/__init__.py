"""Developmental paradigms: one PettingZoo ParallelEnv per paradigm, plus its protocol.

Importing this package registers every env with PettingZoo, e.g.
``pettingzoo.make("parallel", "infantsim/maze_world-v0")``.
"""

import pettingzoo

ENV_IDS = {"maze_world": "infantsim/maze_world-v0", "body_babbling": "infantsim/body_babbling-v0",
           "object_lift": "infantsim/object_lift-v0", "gaze_following": "infantsim/gaze_following-v0",
           "facial_imitation": "infantsim/facial_imitation-v0", "failed_intent": "infantsim/failed_intent-v0"}

for _name, _id in ENV_IDS.items():
    if _id not in pettingzoo.parallel_registry:
        pettingzoo.register("parallel", _id, f"paradigms.{_name}:parallel_env")
