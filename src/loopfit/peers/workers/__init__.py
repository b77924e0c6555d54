"""Worker scripts run by :mod:`loopfit.peers.env` in a peer's own virtual environment.

Each script imports only the standard library, numpy and its peer package (never loopfit):
``python WORKER DATASET.npz SETTINGS_JSON`` fits, prints one JSON line and then serves greedy
actions over stdin/stdout (:mod:`loopfit.peers.workers._protocol`).
"""
