"""Every JSON file designer writes is valid JSON (issue 15 item 3): NaN and
inf, which JSON has not, are written as null and listed under
``null_values`` with what they were."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from designer.results import files
from designer.results.files import to_json


def strict_load(text: str):
    def refuse(token):
        raise ValueError(f"not JSON: {token}")

    return json.loads(text, parse_constant=refuse)


def test_non_finite_numbers_become_null_with_the_reason():
    doc = {"a": math.nan, "b": [1.0, -math.inf], "c": {"d": np.float64(math.inf)},
           "grid": np.array([[1.0, np.nan], [np.inf, 2.0]]), "ok": np.arange(3)}
    for compact in (False, True):
        out = strict_load(to_json(doc, compact=compact))
        assert out["a"] is None and out["b"] == [1.0, None] and out["c"]["d"] is None
        assert out["grid"] == [[1.0, None], [None, 2.0]] and out["ok"] == [0, 1, 2]
        nulls = out["null_values"]
        assert "NaN or inf" in nulls["reason"]
        assert nulls["values"] == {"a": "nan", "b[1]": "-inf", "c.d": "inf",
                                   "grid": "1 nan, 1 inf of 4 entries"}


def test_finite_documents_are_unchanged():
    doc = {"x": [1.5, 2], "y": {"z": "text", "w": None, "v": True}, "n": np.int64(7)}
    assert strict_load(to_json(doc)) == {"x": [1.5, 2], "y": {"z": "text", "w": None, "v": True},
                                         "n": 7}


def test_many_nulls_are_counted_after_the_first_ones():
    doc = {"v": [math.nan] * (files.MAX_NULLS_LISTED + 25)}
    nulls = strict_load(to_json(doc))["null_values"]["values"]
    assert len(nulls) == files.MAX_NULLS_LISTED + 1 and nulls["more"] == "25"


def test_objects_that_are_not_json_are_refused():
    with pytest.raises(TypeError, match="at x"):
        to_json({"x": object()})
