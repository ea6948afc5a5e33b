"""The one Bayesian learner of Shon, Storz, Meltzoff & Rao (2007).

Its four components (all `SparseHistogram`s) are the four terms of Eq. 8:

* forward model P(s'|s,a), from the learner's own babbling ........... term 1
* prior model P(a|s,g), the instructor's policy, from watching ........ term 2
* state model P(s|g), which states "look right" for a goal ............ term 3
* goal prior P(g), how often the instructor picks each goal ........... term 4

Two accounts of development, one algorithm:

* experience (the default; the paper's thesis, section 2.2). The learner always has and
  always learns all four components, and how far it uses each is graded by Bayes
  (`gate="bayes"`, the default). For every condition c of a term (a state and goal of
  the prior model, a goal of the state model...), `SparseHistogram.informative` gives
  the posterior probability w_c that c has a distribution of its own (a Dirichlet draw
  around the null's, with the histogram's own total pseudocount), against a null that
  ignores c (pooled over all conditions; uniform for the goal prior, which has one
  condition), by the Dirichlet-multinomial marginal likelihoods of what c has seen, at
  one prior odds `prior_odds` for every term (the hierarchical test of Kemp, Perfors &
  Tenenbaum 2007). The terms are nested (Eq. 5 and Eq. 8 add
  them in order, and the paper's stages unlock them in that order), so term k is in use
  only if the terms before it are: in condition c it is used with weight

      W_k,c = u_1 ... u_k-1  w_k,c,      u_j = the mean of w over the conditions term j has seen,

  as the mixture  P~(o|c) = W P1(o|c) + (1 - W) P_null(o)  (Bayesian model averaging;
  P1 is c's counts shrunk towards the null, `SparseHistogram.centred`).
  The forward model enters Eq. 5 as u_1 P(s'|s,a) + (1 - u_1) mean_b P(s'|s,b). The
  stage is a measurement: the expected number of leading terms in use,
  u_1 + u_1 u_2 + u_1 u_2 u_3 + u_1 u_2 u_3 u_4 (`stage_expected`), and the discrete stage
  counts the leading terms whose chained use exceeds 0.5 (`stage`).
  Two named alternatives sit beside it: `gate="evidence"` (a term is used, whole, once
  its effective observations per free parameter reach `usable_evidence`; the earlier
  threshold) and `gate="none"` (every term always used, whole).
* maturation (the paper's age timeline, `stage=` given). A locked component neither learns
  nor is used; in Eq. 8 a locked term is dropped (treated as uniform over goals).

Under the two whole-term gates and maturation, a learner that does not use its prior
model cannot imitate, so it keeps babbling (uniformly random actions), and its goal
posterior is flat (the forward-model term cancels across goals). Under `bayes` a
learner whose prior model carries little does what the pooled model says: the
instructor's actions anywhere, which carry nothing about the goal.
"""

from __future__ import annotations

import math

import numpy as np

from .errors import InfantsimError
from .histogram import SparseHistogram, runs
from .stages import Stage


LOG_FLOOR = -745.0     # log of a zero probability: below the log of any float > 0
TERMS = ("forward", "prior", "state", "goal")     # the four terms of Eq. 8, in order
GATES = ("bayes", "evidence", "none")


class Trajectory:
    """A watched or lived trajectory: states s_0..s_T and the actions a_0..a_{T-1} between
    them (None: the actions were not observed). Immutable; unpacks as (states, actions)."""

    __slots__ = ("states", "actions")

    def __init__(self, states, actions=None):
        st = np.array(states, dtype=np.int64)
        if st.ndim != 1 or len(st) < 1:
            raise InfantsimError(f"a trajectory needs at least one state, got {len(st)}")
        ac = None
        if actions is not None:
            ac = np.array(actions, dtype=np.int64)
            if ac.ndim != 1 or len(ac) != len(st) - 1:
                raise InfantsimError(f"a trajectory of {len(st)} states has {len(st) - 1} "
                                     f"actions between them, got {len(ac)}")
            ac.setflags(write=False)
        st.setflags(write=False)
        object.__setattr__(self, "states", st)
        object.__setattr__(self, "actions", ac)

    def __setattr__(self, name, value):
        raise AttributeError("a Trajectory is immutable")

    def __iter__(self):
        return iter((self.states, self.actions))

    def __len__(self) -> int:
        """Its steps (transitions)."""
        return len(self.states) - 1

    def __repr__(self) -> str:
        return f"Trajectory({len(self.states)} states, actions {'seen' if self.actions is not None else 'unseen'})"


def _log(p: float) -> float:
    """log p, with a zero (possible when a pseudocount is 0) floored at LOG_FLOOR."""
    return math.log(p) if p > 0.0 else LOG_FLOOR


def _logs(p: np.ndarray) -> np.ndarray:
    with np.errstate(divide="ignore"):
        return np.where(p > 0.0, np.log(p), LOG_FLOOR)


def _normalise_logs(logs: list[float]) -> np.ndarray:
    m = max(logs)
    if m == -math.inf:
        return np.full(len(logs), 1.0 / len(logs))
    return _exp_normalised([x - m for x in logs])


def _exp_normalised(logs: list[float]) -> np.ndarray:
    """exp(logs) / sum exp(logs), for logs whose maximum is already 0. Fewer than 8 terms
    numpy sums in order, as Python's `sum` does: the same bits, without a ufunc call."""
    p = np.array(logs)
    np.exp(p, out=p)
    p /= sum(p.tolist()) if len(logs) < 8 else _sum(p)
    return p


_sum = np.add.reduce


class Learner:
    """Forward, prior, state and goal models; action selection (Eq. 1-5); intent (Eq. 6-8).

    Parameters (defaults are ours; the paper does not state them)
    ----------
    forward : a forward model (`TabularForwardModel` or `EgocentricForwardModel`).
    stage : None (the default) for development from experience; a `Stage` for the
        maturation account, which locks the terms above it.
    alpha_prior : pseudocount per action of P(a|s,g). 0.1: a state seen once in a
        demonstration already puts ~70% of the mass on the demonstrated action (|A| = 5).
    alpha_state : pseudocount per state of P(s|g); default 1/n_states, i.e. one
        observation's worth spread over all states, whatever the size of the world.
    alpha_goal : pseudocount per goal of P(g). 1.0 (Laplace).
    goal_space : the number of goals P(g) is a distribution over (default n_goals). The
        paper's goals are states (s_G), so a world whose every state could be a goal has
        goal_space = n_states; the learner scores only its n_goals candidate goals, and the
        posterior over them does not depend on goal_space (the normaliser cancels). It
        sets how much data P(g) needs to count as usable.
    prior_odds : gate "bayes": the prior odds, the same for every term and condition, that a
        condition carries a distribution of its own (default 1: even odds, the conventional
        choice when neither model is favoured, Kass & Raftery 1995; ours, set before any
        result was seen).
    usable_evidence : gate "evidence": effective observations per free parameter at which a
        term counts as usable (default 1).
    gate : "bayes" (graded by model comparison, the default), "evidence" (a term is used,
        whole, once usable) or "none" (always used, whole).
    terms : the terms this learner has, in Eq. 8's order (default all four). A paradigm
        whose infant has no use for a term leaves it out: it is never used, and it is not
        a link of the chain of `gate="bayes"`.
    action_selection : "map" (the MAP action of Eq. 5) or "sample" (probability matching).
    """

    def __init__(self, n_states: int, n_actions: int, n_goals: int, forward,
                 stage: Stage | int | None = None, *, alpha_prior: float = 0.1,
                 alpha_state: float | None = None, alpha_goal: float = 1.0,
                 goal_space: int | None = None, usable_evidence: float = 1.0,
                 gate: str = "bayes", prior_odds: float = 1.0, terms=TERMS,
                 action_selection: str = "map"):
        if action_selection not in ("map", "sample"):
            raise InfantsimError(
                f"action_selection must be 'map' or 'sample', got {action_selection!r}")
        if gate not in GATES:
            raise InfantsimError(f"gate must be one of {', '.join(GATES)}, got {gate!r}")
        if not (usable_evidence >= 0 and math.isfinite(usable_evidence)):
            raise InfantsimError(f"usable_evidence must be a finite number >= 0, got {usable_evidence}")
        if not (prior_odds >= 0 and math.isfinite(prior_odds)):
            raise InfantsimError(f"prior_odds must be a finite number >= 0, got {prior_odds}")
        if not terms or any(t not in TERMS for t in terms):
            raise InfantsimError(f"terms must be some of {', '.join(TERMS)}, got {terms!r}")
        self.n_states, self.n_actions, self.n_goals = int(n_states), int(n_actions), int(n_goals)
        self.maturation = stage is not None
        self._stage = Stage(stage) if stage is not None else None
        self.forward = forward
        self.prior = SparseHistogram(self.n_actions, alpha_prior)
        self.state_model = SparseHistogram(
            self.n_states, 1.0 / self.n_states if alpha_state is None else alpha_state)
        self.goal_prior = SparseHistogram(max(self.n_goals, int(goal_space or 0)), alpha_goal)
        self.usable_evidence, self.gate = float(usable_evidence), gate
        self.prior_odds = float(prior_odds)
        self._lo = math.log(prior_odds) if prior_odds > 0 else -math.inf
        self.terms = tuple(t for t in TERMS if t in terms)
        self._bayes = gate == "bayes" and stage is None
        # the stage is measured by the model comparison under gate "none" too (it uses
        # every term whole, but what it has learned is the same measurement)
        self._measured = gate in ("bayes", "none") and stage is None
        self.action_selection = action_selection
        self._chain: dict[str, float] | None = None    # gate bayes: cache, reset on learning
        self._generation = 0                             # counts learning events
        self._trail: list[int] = []
        self._uses: tuple[bool, bool, bool] | None = None     # cache, reset on learning
        self._goal_logs = None                # (terms used, version, log P(g)), cached
        # what depends only on the learned models (a state's desired successor, Eq. 5's
        # MAP actions, a step's Eq. 8 terms), computed once between learning events: every
        # change to a model goes through learn_forward, watch, observe_goal or model_changed
        self._memo: dict = {}

    # ---- evidence, and which terms are used -----------------------------------------
    def evidence(self) -> dict[str, float]:
        """Each term's evidence: effective observations per free parameter over what it
        has seen."""
        return {"forward": self.forward.evidence(), "prior": self.prior.evidence(),
                "state": self.state_model.evidence(), "goal": self.goal_prior.evidence()}

    def usable(self) -> dict[str, bool]:
        """Whether each term counts as usable: gate "bayes", its chained use (`uses`)
        exceeds 0.5; otherwise its evidence meets the criterion (`usable_evidence`)."""
        if self._measured:
            return {t: u > 0.5 for t, u in self.uses().items()}
        return {t: e >= self.usable_evidence and e > 0.0 for t, e in self.evidence().items()}

    def uses(self) -> dict[str, float]:
        """How far each term is in use, 0 to 1: gate "bayes" (and, as a measurement,
        "none"), the chained use u_1 ... u_k (the probability that it and the terms before
        it are informative); otherwise 1 or 0 as the gate (or the stage) says. A term the learner does not
        have is at 0."""
        if self._measured:
            chain, out, run = self._weights(), {}, 1.0
            for t in TERMS:
                if t in self.terms:
                    run *= chain["use_" + t]
                out[t] = run if t in self.terms else 0.0
            return out
        used = (True,) + self._terms_used()
        return {t: float(u and t in self.terms) for t, u in zip(TERMS, used)}

    def own_uses(self) -> dict[str, float]:
        """Each term's own use u_t under gate "bayes" (the mean of `informative` over the
        contexts it has seen), before the chain of the terms before it."""
        chain = self._weights()
        return {t: chain["use_" + t] for t in TERMS}

    @property
    def stage(self) -> int:
        """Maturation: the given stage. Experience: the stage reached, the number of
        leading terms in use (gate "bayes": chained use above 0.5; otherwise usable),
        0 to 4: a measurement of what was learned."""
        if self.maturation:
            return int(self._stage)
        n, usable = 0, self.usable()
        for t in self.terms:             # the leading terms of those the learner has
            if not usable[t]:
                break
            n += 1
        return n

    @property
    def stage_expected(self) -> float:
        """The expected number of leading terms in use, the sum of `uses` (maturation and
        the whole-term gates: the stage itself)."""
        return float(sum(self.uses().values())) if self._measured else float(self.stage)

    def model_changed(self) -> None:
        """Say that one of its models was changed directly (a paradigm's own forward
        model, updated in place): what it kept of the models is forgotten."""
        self._learned()

    def _learned(self) -> None:
        self._uses = None
        self._chain = None
        self._memo = {}
        self._generation += 1

    def _forward_use(self) -> float:
        """u_1: the forward model's use, by the model comparison of its own histogram
        (an action's outcomes against those of any action)."""
        h = getattr(self.forward, "hist", None)
        return h.use(self._lo) if h is not None else 1.0

    def _weights(self) -> dict[str, float]:
        """Gate "bayes": each term's use u_t, and the chain factor of each term, the
        product of the uses of the terms before it that the learner has."""
        if self._chain is None:
            use = {"forward": self._forward_use(), "prior": self.prior.use(self._lo),
                   "state": self.state_model.use(self._lo),
                   "goal": self.goal_prior.use(self._lo, "uniform")}
            chain, run = {}, 1.0
            for t in TERMS:
                chain["use_" + t] = use[t]
                chain[t] = run if t in self.terms else 0.0
                if t in self.terms:
                    run *= use[t]
            self._chain = chain
        return self._chain

    def _w_prior(self, c: int) -> float:
        return self._weights()["prior"] * self.prior.informative(c, self._lo)

    def _w_state(self, g: int) -> float:
        return self._weights()["state"] * self.state_model.informative(g, self._lo)

    def _prior_row(self, c: int) -> list[float]:
        """P(a|c) as Eq. 5 and Eq. 8 use it: gate "bayes", the mixture with the pooled
        prior model; otherwise the learned row."""
        if not self._bayes:
            return self.prior.prob_row(c)
        w = self._w_prior(c)
        q = self.prior.null_probs()
        return [w * p + (1.0 - w) * x for p, x in zip(self.prior.centred_row(c), q)]

    def state_prob(self, g: int, s: int) -> float:
        """P(s|g) as Eq. 8 uses it (gate "bayes": the mixture with the pooled P(s))."""
        if not self._bayes:
            return self.state_model.prob(g, s)
        w = self._w_state(g)
        return w * self.state_model.centred(g, s) + (1.0 - w) * self.state_model.null_probs()[s]

    def action_prior(self, s: int, g: int) -> np.ndarray:
        """P(a|s,g) as the learner uses it in Eq. 5 and Eq. 8: gate "bayes", the mixture
        of its own row with the pooled prior model; otherwise the learned row when the
        prior model is in use, the pooled one when it is not."""
        c = self._code(s, g)
        if self._bayes:
            return np.array(self._prior_row(c))
        if self.uses_prior_model:
            return self.prior.probs(c)
        return np.array(self.prior.null_probs())

    def _terms_used(self) -> tuple[bool, bool, bool]:
        if self._uses is None:
            if self._bayes:           # used in part (see `uses`), if the learner has it
                self._uses = tuple(t in self.terms for t in TERMS[1:])
            elif self.maturation:
                st = self._stage
                self._uses = (st >= Stage.BODY_IMITATION, st >= Stage.OBJECT_IMITATION,
                              st >= Stage.INFERRING_INTENT)
            elif self.gate == "none":
                self._uses = (True, True, True)
            else:
                u = self.usable()
                self._uses = (u["prior"], u["state"], u["goal"])
        return self._uses

    @property
    def uses_prior_model(self) -> bool:
        return self._terms_used()[0]

    @property
    def uses_state_model(self) -> bool:
        return self._terms_used()[1]

    @property
    def uses_goal_prior(self) -> bool:
        return self._terms_used()[2]

    def _learns(self, k: int) -> bool:
        """Maturation locks learning too; from experience every term always learns."""
        return not self.maturation or self._terms_used()[k]

    def _code(self, s: int, g: int) -> int:
        return s * self.n_goals + g

    # ---- learning -------------------------------------------------------------------
    def babble(self, rng: np.random.Generator) -> int:
        """A random motor command (body babbling)."""
        return int(rng.integers(self.n_actions))

    def learn_forward(self, states, actions, next_states, stream: bool = True) -> None:
        """Update P(s'|s,a) from the learner's own transitions (vectorised). By default they
        are one run of its own movements, so a transition repeated unchanged from step to
        step counts once as evidence; `stream=False` for a batch of separate episodes."""
        self.forward.update(states, actions, next_states, stream=stream)
        self._learned()

    def watch(self, states, actions, goal: int, stream: bool = True) -> None:
        """Learn from one watched trajectory s_0..s_T towards `goal`. Every step is
        counted; as evidence, a step that repeats the one before unchanged counts once
        (`histogram.runs`). `stream=False`: the steps are separate episodes.

        `actions` holds a_0..a_{T-1}, or is None when the instructor's actions are not
        observed: then each step adds the Eq. 5 posterior P(a|s,s',g) as soft counts
        (an online EM step with the current prior model).
        """
        states, actions = Trajectory(states, actions)        # lengths checked
        if self._learns(0) and len(states) > 1:
            codes = states[:-1] * self.n_goals + goal
            if actions is not None:
                self.prior.update(codes, actions,
                                  effective=runs(codes, actions) if stream else None)
            else:
                n = runs(codes) if stream else len(codes)
                for s, s2, c in zip(states[:-1].tolist(), states[1:].tolist(), codes.tolist()):
                    for a, w in enumerate(self.action_posterior(s, s2, goal)):
                        if w > 0.0:
                            self.prior.add(c, a, float(w), effective=w * n / len(codes))
        if self._learns(1):
            self.state_model.update(np.full(len(states), goal), states,
                                    effective=runs(states) if stream else None)
        self._learned()

    def observe_goal(self, goal: int) -> None:
        """Count one goal the instructor was seen to choose (learns P(g))."""
        if self._learns(2):
            self.goal_prior.add(0, goal)
            self._learned()

    # ---- action selection, Eq. 1-5 --------------------------------------------------
    def action_posterior(self, s: int, s_next: int, g: int) -> np.ndarray:
        """P(a|s,s',g) ∝ P(s'|s,a) P(a|s,g), Eq. 5. Uniform if no action can reach s'."""
        w = self._action_weights(s, s_next, g)
        z = sum(w)
        if z <= 0.0:
            return np.full(self.n_actions, 1.0 / self.n_actions)
        return np.array(w) / z

    def _action_weights(self, s: int, s_next: int, g: int) -> list[float]:
        """P(s'|s,a) P(a|s,g) for every a, unnormalised (Eq. 5)."""
        fwd = self._forward_to(s, s_next)
        if not self.uses_prior_model:
            return fwd
        return [f * p for f, p in zip(fwd, self._prior_row(self._code(s, g)))]

    def _forward_to(self, s: int, s_next: int) -> list[float]:
        """P(s'|s,a) for every a as Eq. 5 uses it (gate "bayes": u_1 P(s'|s,a) + (1 - u_1)
        mean_b P(s'|s,b), the mixture with a forward model that ignores the action)."""
        probs_to = getattr(self.forward, "probs_to", None)    # a model may only have prob
        fwd = (probs_to(s, s_next) if probs_to is not None
               else [self.forward.prob(s, a, s_next) for a in range(self.n_actions)])
        if self._bayes:
            u = self._weights()["use_forward"] if "forward" in self.terms else 0.0
            if u < 1.0:
                m = (1.0 - u) * sum(fwd) / len(fwd)
                fwd = [u * f + m for f in fwd]
        return fwd

    def begin_episode(self) -> None:
        """Forget the trail of own states (call before each imitation trial)."""
        self._trail = []

    def _record(self, s: int) -> None:
        t = self._trail
        if len(t) >= 2 and t[-2] == s:
            t.pop()                     # stepped back along the trail
        elif not t or t[-1] != s:
            t.append(s)

    def desired_next_state(self, s: int, g: int) -> int | None:
        """The state the learner tries to reach next when imitating towards goal g.

        * At a state seen in demonstrations for g: the instructor's most probable
          successor other than s, argmax_{s'!=s} sum_a P(s'|s,a) P(a|s,g).
        * Elsewhere, when it uses its state model: the successor that looks most right
          for g, argmax P(s'|g) over the states its forward model can reach.
        * Otherwise: the previous state on its own trail (retrace towards where the
          demonstrations were), or None when there is nowhere to go back to.
        """
        key = ("next", s, g)
        if key not in self._memo:            # the first two depend only on the models
            self._memo[key] = self._next_by_models(s, g)
        best = self._memo[key]
        if best is not None:
            return best
        if len(self._trail) >= 2:
            return self._trail[-2]
        return None

    def _next_by_models(self, s: int, g: int) -> int | None:
        """`desired_next_state` by the prior, forward and state models, or None."""
        c = self._code(s, g)
        if self.prior.total(c) > 0.0:
            pred: dict[int, float] = {}
            for a, pa in enumerate(self._prior_row(c)):
                for s2, p in self.forward.predict(s, a).items():
                    pred[s2] = pred.get(s2, 0.0) + pa * p
            pred.pop(s, None)
            if pred:
                return max(pred, key=pred.__getitem__)
        if not self.uses_state_model:
            return None
        # the states its forward model can reach, each once, in the order the actions'
        # predictions first name them (a state met again cannot beat itself)
        reachable = dict.fromkeys(s2 for a in range(self.n_actions) for s2 in self.forward.predict(s, a))
        best, score = None, 0.0
        if self._bayes:
            # the reachable state that looks most right for g, as P~(s'|g) weighs it
            # against how often any goal's demonstrations pass it
            seen_any = self.state_model.pooled_count
            for s2 in reachable:
                if s2 == s or seen_any(s2) <= 0.0:          # no demonstration passed it
                    continue
                p = self.state_prob(g, s2)
                if p > score:
                    best, score = s2, p
            return best
        for s2 in reachable:                # the one its demonstrations for g passed most
            n = self.state_model.count(g, s2)
            if s2 != s and n > score:
                best, score = s2, n
        return best

    def act(self, s: int, g: int, rng: np.random.Generator) -> int:
        """Choose an action at s when imitating towards goal g (Eq. 5, MAP or sampled)."""
        if not self.uses_prior_model:        # a whole-term gate (or the stage) locks it
            return self.babble(rng)
        self._record(s)
        target = self.desired_next_state(s, g)
        if target is None:
            return self.babble(rng)
        if self.action_selection == "sample":
            return int(rng.choice(self.n_actions, p=self.action_posterior(s, target, g)))
        key = ("map", s, target, g)
        ties = self._memo.get(key)
        if ties is None:
            w = self._action_weights(s, target, g)  # the MAP action, as action_posterior
            z = sum(w)                              # would give it, without numpy
            post = [x / z for x in w] if z > 0.0 else [1.0 / self.n_actions] * self.n_actions
            best = max(post)
            ties = self._memo[key] = [a for a, x in enumerate(post) if x >= best - 1e-12]
        return ties[0] if len(ties) == 1 else int(rng.choice(ties))

    # ---- intent inference, Eq. 6-8 --------------------------------------------------
    def intent_loglik(self, s: int, a: int | None, s_next: int,
                      state_term: bool = True) -> list[float]:
        """log of P(s'|s,a) P(a|s,g) P(s|g) for each goal g (Eq. 8 without P(g)).

        With a = None (actions not observed) the first two terms become
        sum_a P(s'|s,a) P(a|s,g): the forward model then matters. Locked terms drop out.
        """
        if a is not None:
            return self._loglik_seen(s, a, s_next, state_term)
        uses_prior, uses_state, _ = self._terms_used()
        logs = []
        if self._bayes:
            fa = self._forward_to(s, s_next)
        else:
            fwd = self.forward.prob
            fa = [fwd(s, b, s_next) for b in range(self.n_actions)]
        for g in range(self.n_goals):
            c = self._code(s, g)
            if uses_prior:
                row = self._prior_row(c) if self._bayes else None
                m = sum(fb * (row[b] if row else self.prior.prob(c, b)) for b, fb in enumerate(fa))
                l = _log(m)
            else:
                m = sum(fa) / self.n_actions
                l = _log(m)
            if state_term and uses_state:
                l += _log(self.state_prob(g, s))
            logs.append(l)
        return logs

    def _loglik_seen(self, s: int, a: int, s_next: int, state_term: bool,
                     plus: list[float] | None = None) -> list[float]:
        """`intent_loglik` with the action seen, in one pass over the goals (the hot path
        of intent inference); `plus[g]` is added last, as a caller adding it would."""
        key = ("seen", s, a, s_next, state_term)
        logs = self._memo.get(key)
        if logs is None:
            logs = self._memo[key] = self._loglik_terms(s, a, s_next, state_term)
        return list(logs) if plus is None else [x + y for x, y in zip(logs, plus)]

    def _loglik_terms(self, s: int, a: int, s_next: int, state_term: bool) -> list[float]:
        """log P(s'|s,a) P(a|s,g) P(s|g) for each goal g, Eq. 8 without P(g), with the
        terms in use (kept by `_loglik_seen` until the learner learns)."""
        uses_prior, uses_state, _ = self._terms_used()
        state_term = state_term and uses_state
        lf, base = _log(self.forward.prob(s, a, s_next)), s * self.n_goals
        if self._bayes:
            return self._loglik_graded(s, a, lf, base, state_term)
        pri, sta, log, floor = self.prior.prob, self.state_model.prob, math.log, LOG_FLOOR
        logs = []
        for g in range(self.n_goals):
            if uses_prior:
                p = pri(base + g, a)
                x = lf + (log(p) if p > 0.0 else floor)
            else:
                x = lf + 0.0
            if state_term:
                p = sta(g, s)
                x += log(p) if p > 0.0 else floor
            logs.append(x)
        return logs

    def _loglik_graded(self, s, a, lf, base, state_term):
        """`_loglik_terms` under gate "bayes": each term as its mixture with the null."""
        chain = self._weights()
        fp, fs = chain["prior"], chain["state"]
        pri, wp, qa = self.prior.centred, self.prior.informative, self.prior.null_probs()[a]
        sta, ws, qs = self.state_model.centred, self.state_model.informative, self.state_model.null_probs()[s]
        lo, log, floor = self._lo, math.log, LOG_FLOOR
        logs = []
        for g in range(self.n_goals):
            x = lf + 0.0
            if fp > 0.0:
                w = fp * wp(base + g, lo)
                p = w * pri(base + g, a) + (1.0 - w) * qa
                x += log(p) if p > 0.0 else floor
            if state_term and fs > 0.0:
                w = fs * ws(g, lo)
                p = w * sta(g, s) + (1.0 - w) * qs
                x += log(p) if p > 0.0 else floor
            logs.append(x)
        return logs

    def goal_logprior(self) -> list[float]:
        """log P(g) for every goal (zeros while the goal prior is not in use)."""
        return list(self._goal_logprior())

    def _goal_logprior(self) -> list[float]:
        """`goal_logprior`, cached until the goal prior learns (do not modify it)."""
        uses, version = self._terms_used(), self.goal_prior.version
        cached = self._goal_logs
        if self._bayes:          # the weight depends on every term's learning too
            version = (version, self._generation)
        if cached is None or cached[0] is not uses or cached[1] != version:
            if not uses[2]:
                logs = [0.0] * self.n_goals
            elif self._bayes:      # P~(g) = W P(g) + (1 - W) / |goal space|
                w = self._weights()["goal"] * self.goal_prior.informative(0, self._lo, "uniform")
                u = 1.0 / self.goal_prior.n_outcomes
                logs = [_log(w * self.goal_prior.prob(0, g) + (1.0 - w) * u)
                        for g in range(self.n_goals)]
            else:
                logs = [_log(self.goal_prior.prob(0, g)) for g in range(self.n_goals)]
            self._goal_logs = cached = (uses, version, logs)
        return cached[2]

    def intent(self, s: int, a: int | None, s_next: int) -> np.ndarray:
        """Per-step goal posterior P(g|s,a,s') of Eq. 8 (the paper's version)."""
        lp = self._goal_logprior()
        if a is not None:
            key = ("intent", s, a, s_next)
            post = self._memo.get(key)
            if post is None:
                post = self._memo[key] = _normalise_logs(self._loglik_seen(s, a, s_next, True, lp))
            return post.copy()
        return _normalise_logs([x + y for x, y in zip(self.intent_loglik(s, a, s_next), lp)])

    def intent_trajectory(self, states, actions) -> np.ndarray:
        """Eq. 8 at every step of a watched trajectory, shape (steps, goals): the same
        posteriors as calling `intent` step by step, with the histogram reads vectorised.
        With actions observed, P(s'|s,a) is the same for every goal and cancels in the
        normalisation, so it is not read; with actions unseen this falls back to `intent`."""
        if actions is None:
            return np.array([self.intent(s, None, s2) for s, s2 in zip(states[:-1], states[1:])])
        logs = self._step_logliks(states, actions) + np.asarray(self.goal_logprior())[:, None]
        p = np.exp(logs - logs.max(axis=0))
        return (p / p.sum(axis=0)).T

    def _step_logliks(self, states, actions) -> np.ndarray:
        """log P(a_t|s_t,g) + log P(s_t|g), goals x steps, with the terms in use (Eq. 8
        without P(g); P(s'|s,a) is the same for every goal with actions seen)."""
        # goals x steps: reductions over a few long rows are fast in numpy
        s = np.asarray(states[:-1], dtype=np.int64)[None, :]
        g = np.arange(self.n_goals)[:, None]
        logs = np.zeros((self.n_goals, s.shape[1]))
        if self.uses_prior_model:
            a = np.asarray(actions, dtype=np.int64)[None, :]
            if self._bayes:
                c = self._code(s, g)
                w = self._weights()["prior"] * self.prior.informative_at(c, self._lo)
                p = (w * self.prior.centred_at(c, a)
                     + (1.0 - w) * np.asarray(self.prior.null_probs())[a])
            else:
                p = self.prior.probs_at(self._code(s, g), a)
            logs += _logs(p)
        if self.uses_state_model:
            if self._bayes:
                w = self._weights()["state"] * self.state_model.informative_at(g, self._lo)
                p = (w * self.state_model.centred_at(g, s)
                     + (1.0 - w) * np.asarray(self.state_model.null_probs())[s])
            else:
                p = self.state_model.probs_at(g, s)
            logs += _logs(p)
        return logs

    def goal_posterior_product(self, trajectories) -> np.ndarray:
        """P(g | watched trajectories) under the learner's own model of what it watched, the
        steps as independent draws: P(g) prod_t P(a_t|s_t,g) P(s_t|g), the per-step terms of
        Eq. 8 multiplied, P(g) once (our variant beside per-step Eq. 8; actions seen)."""
        logs = np.asarray(self.goal_logprior(), dtype=float)
        for t in trajectories:
            states, actions = t if isinstance(t, Trajectory) else Trajectory(*t)
            if len(states) > 1:
                logs = logs + self._step_logliks(states, actions).sum(axis=1)
        return _normalise_logs(logs.tolist())

    def intent_tracker(self) -> IntentTracker:
        """Accumulated (sequential Bayes) goal posterior over a trajectory: our variant."""
        return IntentTracker(self)

    def prior_counts(self, s: int, g: int) -> tuple[np.ndarray, float]:
        """What the prior model has watched in (s, g): counts per action, and their total."""
        c = self._code(s, g)
        return (np.array([self.prior.count(c, a) for a in range(self.n_actions)]),
                float(self.prior.total(c)))

    def policy(self, s: int, g: int) -> np.ndarray:
        """The learned prior model P(a|s,g) over all actions (Fig. 4d)."""
        return self.prior.probs(self._code(s, g))

    # ---- criticality, Fig. 5b -------------------------------------------------------
    def action_entropy(self, s: int, g: int) -> float:
        """Entropy (nats) of P(a|s,g): low entropy marks a critical state (Fig. 5b)."""
        return self.prior.entropy(self._code(s, g))


class IntentTracker:
    """Accumulated intent (our variant beside the paper's per-step Eq. 8): sequential Bayes
    over the whole trajectory,

        P(g | s_0..s_t, a_0..a_t-1) ∝ P(g) P(s_0|g) prod_tau P(s_tau+1|s_tau,a_tau) P(a_tau|s_tau,g),

    the exact posterior for an instructor following a goal-conditioned Markov policy. The
    state model enters once, for the first state, not at every step (that would count the
    same evidence again and again). Locked terms drop out, as in Eq. 8.
    """

    def __init__(self, learner: Learner):
        self.learner = learner
        self.log_post: list[float] | None = None

    def update(self, s: int, a: int | None, s_next: int) -> np.ndarray:
        lrn = self.learner
        if self.log_post is None:
            self.log_post = lrn.goal_logprior()
            if lrn.uses_state_model:
                self.log_post = [x + _log(lrn.state_prob(g, s))
                                 for g, x in enumerate(self.log_post)]
        if a is not None:
            post = lrn._loglik_seen(s, a, s_next, False, self.log_post)
        else:
            post = [x + y for x, y in zip(self.log_post, lrn.intent_loglik(s, a, s_next, False))]
        m = max(post)
        self.log_post = [x - m for x in post]   # keep it bounded; its maximum is now 0
        if m == -math.inf:
            return _normalise_logs(self.log_post)
        return _exp_normalised(self.log_post)
