"""Peer libraries beside loopfit: Stable-Baselines3 models as controllers (:mod:`.sb3`), and
d3rlpy and MushroomRL run in their own virtual environments (:mod:`.env`, :mod:`.workers`).

Imported only when a benchmark asks for a peer; nothing here is needed to use loopfit.
"""
