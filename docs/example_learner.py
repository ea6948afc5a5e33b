"""An example learner for infantsim (docs/learners.md): it repeats what it saw adults do.

Run it as the infant, from any folder:

    infantsim run maze_world --learner example_learner.py:Imitator --subjects 8 --age 6 18
"""

import numpy as np


class Imitator:
    name, version = "imitator", "1"

    def begin(self, paradigm, spaces, rng):
        self.n_actions, self.rng = spaces["action"].n, rng
        self.seen = {}              # (observation, goal) -> counts of the adults' actions
        self.goal = None

    def babble(self, observation):  # body babbling: any command of its own
        return int(self.rng.integers(self.n_actions))

    def felt(self, observations, actions):
        pass                        # it keeps no model of its own body

    def watch(self, observations, actions, goal):
        if actions is None or goal is None:
            return
        for s, a in zip(observations, actions):
            self.seen.setdefault((s, goal), np.zeros(self.n_actions))[a] += 1

    def see_goal(self, goal):
        pass

    def begin_trial(self, goal):
        self.goal = goal

    def act(self, observation):
        counts = self.seen.get((observation, self.goal))
        if counts is None:
            return int(self.rng.integers(self.n_actions))
        return int(np.argmax(counts))
