"""Reading what a team did: analyses of a :class:`~plancomm.rollout.Trace`, the one recording
that :func:`~plancomm.rollout.play_episodes` makes of ``E`` evaluation episodes played in
lockstep (one per environment).

What a trace says:

* per episode, ``(E, ...)``: ``success``, ``length``, the return ``ret``, the two ``goals``'
  cells, ``swap`` (agent 1 sees the goals in swapped order) and ``final_goal`` (the goal each
  agent stood on when the episode succeeded, else -1);
* per step, as *rows* ``(N, ...)``, one per (episode, step) inside an episode, sorted by
  episode then step (``trace.episode``, ``trace.step``): the fields asked for in ``record``
  (the messages ``sent`` and ``received``, the ``actions``, the true ``positions`` before and
  ``next_positions`` after the joint move, the newest ``obs`` frame) and whatever an
  ``observe`` callback returned (a model's internals caught by forward hooks), read as
  ``trace["actions"]`` or ``trace.actions``;
* ``trace.dense(name)`` lays a per-step field out as ``(E, T, ...)`` with -1 after an
  episode's end, and ``trace.alive`` ``(E, T)`` says which steps belong to an episode.

The modules ask different questions of the same trace:

* :mod:`plancomm.analysis.protocol`: what emergent messages carry (mutual information with the
  sender's goal, its actions, the teammate's next action), for any team that talks;
* :mod:`plancomm.analysis.probes`: what an Intention Communication agent carries inside (linear
  probes of its latent states, plans and messages);
* :mod:`plancomm.analysis.gradients`: which parameters of that agent the message term of the
  loss reaches, with the straight-through estimator on or off.

The generic ridge probes they use are in :mod:`plancomm.regression`.
"""
