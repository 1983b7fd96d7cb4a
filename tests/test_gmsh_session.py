"""Repeatable meshing: every gmsh session starts the C library's random stream afresh.

gmsh's meshers draw on ``rand()``; unseeded, the same ATHENA-1 case meshed two bodies
differently from one run to the next (fem/mesh/gmsh.py, ``_seed_c_random``).  The
reference is the C library itself: the draws after two sessions are the same, whatever was
drawn in between, and on glibc they are its documented stream for seed 0 (= seed 1)."""

from __future__ import annotations

import ctypes
import ctypes.util
import platform

import pytest

from fem.mesh.gmsh import session


def test_every_gmsh_session_starts_the_c_random_stream_afresh():
    name = ctypes.util.find_library("c")
    if name is None:
        pytest.skip("no C library found by ctypes on this platform")
    libc = ctypes.CDLL(name)
    draws = []
    for k in range(2):
        for _ in range(5 + k):  # a different history before each session
            libc.rand()
        with session("seeded"):
            draws.append([libc.rand() for _ in range(3)])
    assert draws[0] == draws[1]
    if platform.libc_ver()[0] == "glibc":
        assert draws[0] == [1804289383, 846930886, 1681692777]
