"""athena-fem: a small, verified linear-elastic finite-element engine.

Units throughout are the Abaqus mm system: mm, N, MPa, tonne, s.
The engine knows nothing about robots; see ``geometry`` for those.
"""

__version__ = "0.1.0"
