"""IPOPT's BLAS runs on one thread unless the user asks otherwise
(designer.design.nlp.single_threaded_blas: two threads on two cores made
the six-strap-on NLP 20 % slower)."""

import ctypes
import os
from pathlib import Path

import casadi as ca
import pytest

from designer.design.nlp import single_threaded_blas

LIB = Path(ca.__file__).parent / "libcasadi-tp-openblas.so.0"


@pytest.mark.skipif(not LIB.exists() or "OPENBLAS_NUM_THREADS" in os.environ,
                    reason="another CasADi build, or the user sets the threads")
def test_ipopt_blas_is_single_threaded():
    single_threaded_blas()
    assert ctypes.CDLL(str(LIB)).openblas_get_num_threads() == 1
