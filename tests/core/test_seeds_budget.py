"""core.seeds.derive_seed (seeds from params and input ids) and core.budget.SafetyClock."""
from __future__ import annotations

import pickle
import subprocess
import sys

import pytest

from propcover.core.budget import SafetyClock
from propcover.core.errors import PropcoverError, SafetyTimeExceeded
from propcover.core.seeds import SEED_MODULUS, derive_seed


def test_derive_seed_is_a_pure_function_of_its_parts():
    a = derive_seed(0, "liftoff", 3, 17, 0)
    assert a == derive_seed(0, "liftoff", 3, 17, 0)
    assert 1 <= a <= SEED_MODULUS
    # every part matters, also its position and type (1 vs "1")
    others = {derive_seed(1, "liftoff", 3, 17, 0), derive_seed(0, "restart", 3, 17, 0),
              derive_seed(0, "liftoff", 17, 3, 0), derive_seed(0, "liftoff", 3, 17, 1),
              derive_seed(0, "liftoff", "3", 17, 0)}
    assert a not in others and len(others) == 5


def test_derive_seed_is_the_same_in_another_process():
    code = "from propcover.core.seeds import derive_seed; print(derive_seed(7, 'x', 2**40, -3))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert int(out) == derive_seed(7, "x", 2**40, -3)


@pytest.mark.parametrize("bad", [1.5, None, True, (1, 2)])
def test_derive_seed_refuses_parts_without_an_exact_form(bad):
    with pytest.raises(TypeError, match="ints and strings"):
        derive_seed(1, bad)


def test_safety_clock_fires_once_and_names_the_step():
    t = iter([0.0, 0.5, 2.0, 3.0, 3.0])
    clock = SafetyClock(1.0, lambda: next(t))
    assert not clock.expired() and clock.expired() and clock.fired
    err = clock.fail("GLNS on 9 sets", "max_iterations = 10", "gtsp.safety_time_s")
    assert isinstance(err, SafetyTimeExceeded) and isinstance(err, PropcoverError)
    assert "GLNS on 9 sets ran past its safety time of 1 s (after 3.0 s)" in str(err)
    assert "max_iterations = 10" in str(err) and "gtsp.safety_time_s" in str(err)
    assert str(pickle.loads(pickle.dumps(err))) == str(err)  # crosses a process pool intact
    assert not SafetyClock(None).expired()
