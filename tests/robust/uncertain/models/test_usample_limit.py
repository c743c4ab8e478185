"""usample's sample count is bounded (a typo must not allocate 10**9 systems)."""

from __future__ import annotations

import numpy as np
import pytest

from muarc.errors import MuarcError
from muarc.robust.uncertain.errors import UncertainTypeError
from muarc.robust.uncertain.models.sampling import USAMPLE_MAX
from muarc.uncertain import ureal, usample


@pytest.mark.parametrize(
    ("n", "err", "msg"),
    [
        (
            10**9,
            ValueError,
            "n: expected at most 1000000 samples (each one a system or matrix held in memory; "
            "draw in batches), found 1000000000",
        ),
        (USAMPLE_MAX + 1, ValueError, "n: expected at most 1000000 samples"),
        (0, UncertainTypeError, "n: expected an integer >= 1, found 0"),
        (2.0, UncertainTypeError, "n: expected an integer >= 1, found 2.0"),
    ],
)
def test_bad_sample_counts(n, err, msg):
    k = ureal("k", 2.0, percentage=20)
    with pytest.raises(err) as info:
        usample(k * k, n)
    assert str(info.value).startswith(msg)
    assert isinstance(info.value, MuarcError)


def test_counts_within_the_limit_sample():
    k = ureal("k", 2.0, percentage=20)
    samples, values = usample(k, 3, rng=np.random.default_rng(0))
    assert len(samples) == len(values) == 3 and USAMPLE_MAX == 10**6
