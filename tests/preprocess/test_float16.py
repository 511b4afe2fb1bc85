"""The vectorised float16 conversions equal numpy's casts bit for bit (the store's bytes depend on them)."""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from admbench.preprocess.float16 import nonzero_float16, to_float16, to_float32

_BITS16 = arrays(np.uint16, st.tuples(st.integers(1, 6), st.integers(1, 300)))
_FLOATS32 = arrays(np.float32, st.tuples(st.integers(1, 6), st.integers(1, 300)),
                   elements=st.floats(width=32, allow_nan=False))


def test_every_float16_widens_to_numpys_float32():
    every = np.arange(1 << 16, dtype=np.uint32).astype(np.uint16).view(np.float16).reshape(4, 128, 128)
    got, want = to_float32(every), every.astype(np.float32)
    assert got.dtype == np.float32 and got.shape == want.shape
    nan = np.isnan(want)
    assert np.isnan(got[nan]).all() and np.array_equal(got[~nan].view(np.uint32), want[~nan].view(np.uint32))


@settings(max_examples=60, deadline=None)
@given(_FLOATS32)
def test_narrowing_rounds_as_numpy(values):
    out = np.empty(values.shape, np.float16)
    with np.errstate(over="ignore"):      # beyond 65504: inf, as numpy's cast gives (and says)
        want = values.astype(np.float16)
        to_float16(values, out)
    assert np.array_equal(out.view(np.uint16), want.view(np.uint16))


@settings(max_examples=60, deadline=None)
@given(_BITS16)
def test_nonzero_on_the_bits_equals_the_float_compare(bits):
    values = bits.view(np.float16)
    assert np.array_equal(nonzero_float16(values), values != 0)


def test_a_non_contiguous_array_falls_back_to_numpy():
    values = (np.arange(40, dtype=np.float32).reshape(5, 8) / 3).astype(np.float16)[:, ::2]
    assert not values.flags.c_contiguous
    assert np.array_equal(to_float32(values), values.astype(np.float32))
