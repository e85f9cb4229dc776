"""The compiled one-pose twin of the feedforward law (control.laws.feedforward_kernel):
equal to the numpy law to rounding at random motions and models, and its bad input."""

import numpy as np
import pytest

from stewart_fapc.control.blocks.feedforward import feedforward_model
from stewart_fapc.control.laws.feedforward import inverse_dynamics_forces
from stewart_fapc.control.laws.feedforward_kernel import OnePoseInverseDynamics

from tests.control.laws.test_feedforward import SCENARIO, random_motion


@pytest.mark.parametrize("scale", [1.0, 0.5, 1.5])
@pytest.mark.parametrize("viscous", [True, False])
def test_equals_the_numpy_law_at_random_motions(scale, viscous):
    model = feedforward_model(SCENARIO).scaled(scale)
    twin = OnePoseInverseDynamics(model, viscous=viscous)
    rng = np.random.default_rng(11)
    for _ in range(50):
        q, qd, qdd = random_motion(rng)
        expected = inverse_dynamics_forces(model, q, qd, qdd, viscous=viscous)
        got = twin(q, qd, qdd)
        assert got.shape == (6,)
        # Rounding only: the sums and the 6x6 solve are ordered differently.
        np.testing.assert_allclose(got, expected, rtol=1e-12, atol=1e-9)


def test_bad_input_names_what_is_wrong():
    twin = OnePoseInverseDynamics(feedforward_model(SCENARIO))
    q, qd, qdd = random_motion(np.random.default_rng(0))
    with pytest.raises(ValueError, match="pose rate is not finite"):
        twin(q, np.where(np.arange(6) == 2, np.nan, qd), qdd)
    with pytest.raises(ValueError, match=r"pose acceleration must have shape \(6,\)"):
        twin(q, qd, qdd[:5])
