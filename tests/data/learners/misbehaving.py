import time
class Raiser:
    name, version = "raiser", "0"
    def begin(self, paradigm, spaces, rng): self.rng = rng
    def babble(self, obs): raise ValueError("boom")
    def felt(self, o, a): pass
    def watch(self, o, a, g): pass
    def see_goal(self, g): pass
    def begin_trial(self, g): pass
    def act(self, obs): return 0
class Outside(Raiser):
    def babble(self, obs): return 7
class Hang(Raiser):
    def babble(self, obs): time.sleep(100)


class Swallower(Raiser):
    """Hangs, and catches every Exception on the way: the time limit must still end it."""
    def babble(self, obs):
        while True:
            try:
                time.sleep(100)
            except Exception:
                pass


class Texter(Raiser):
    def babble(self, obs): return "1"
