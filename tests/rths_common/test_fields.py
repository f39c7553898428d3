"""The shared field checks: values converted, bad ones refused with the field's dotted name."""

import math

import numpy as np
import pytest

from rths_common import fields as F


def test_conversions():
    assert F.number("a.b", "2.5") == 2.5
    assert F.integer("a.n", 3.0) == 3 and F.integer("a.n", "12") == 12 and F.integer("a.n", np.int64(4)) == 4
    assert F.numbers("a.x", 1) == (1.0,)
    assert F.choice("a.m", "x", ("x", "y")) == "x"
    assert F.known_keys("a", None, ["x"]) == {}


@pytest.mark.parametrize(
    "call,msg",
    [
        (lambda: F.number("truck.speed", math.nan), "truck.speed: must be finite"),
        (lambda: F.number("truck.speed", True), "truck.speed: must be a number"),
        (lambda: F.positive("truck.speed", -3), "truck.speed: must be > 0, got -3"),
        (lambda: F.nonnegative("x.y", -1e-9), "x.y: must be >= 0"),
        (lambda: F.integer("bridge.modes", 2.5), "bridge.modes: must be an integer"),
        (lambda: F.integer("bridge.modes", 0, minimum=1), "bridge.modes: must be >= 1"),
        (lambda: F.boolean("dampers.brace", "yes"), "dampers.brace: must be true or false"),
        (lambda: F.choice("run.method", "euler", ("zoh", "foh")), "run.method: must be one of zoh, foh"),
        (lambda: F.numbers("dampers.x", [1, "a"]), r"dampers.x\[1\]: must be a number"),
        (lambda: F.known_keys("truck", {"sped": 1}, ["speed"]), "truck.sped: unknown field"),
        (lambda: F.known_keys("truck", [1], ["speed"]), "truck: must be a mapping"),
    ],
)
def test_errors_name_the_field(call, msg):
    with pytest.raises(ValueError, match=msg):
        call()
