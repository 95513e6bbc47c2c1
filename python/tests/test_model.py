"""A Python model in the explorer's loop: a tiny k-nearest-neighbours Beta model in place of
the smoothed Beta, under built-in and Python strategies, and its errors."""

import numpy as np
import pytest

import afford

SMALL = dict(trials=6, seed=2, objects="ball,mug", stride=6)


class KnnBeta:
    """Beta(1 + successes, 1 + failures) of the k nearest trials (Euclidean, raw features)."""

    def __init__(self, k=3):
        self.k, self.xs, self.s, self.u = k, [], [], []
        self.refits_at, self.returned = [], []

    def posterior(self, X):
        assert X.dtype == np.float64 and X.shape[1] == 151
        if not self.xs:
            alpha, beta = np.ones(len(X)), np.ones(len(X))
        else:
            data = np.array(self.xs)
            distance = ((X[:, None, :] - data[None, :, :]) ** 2).sum(axis=2)
            nearest = np.argsort(distance, axis=1, kind="stable")[:, : self.k]
            alpha = 1.0 + np.array(self.s)[nearest].sum(axis=1)
            beta = 1.0 + np.array(self.u)[nearest].sum(axis=1)
        self.returned.append((alpha, beta))
        return alpha, beta

    def add(self, x, s, u):
        assert x.shape == (151,) and (s, u) in ((1.0, 0.0), (0.0, 1.0))
        self.xs.append(np.array(x))
        self.s.append(s)
        self.u.append(u)

    def refit(self):
        self.refits_at.append(len(self.xs))


def test_a_python_model_learns_in_the_loop_reproducibly(tmp_path):
    config = tmp_path / "run.toml"
    config.write_text('[strategy]\nname = "greedy"\n[refit]\nfirst = 2\nfactor = 2\n')
    model = KnnBeta()
    run = afford.explore("greedy", model=model, config=config, **SMALL)
    assert run.model is model and len(run.trials) == 6
    valid = [t for t in run.trials if t["reason"] != "invalid"]
    assert len(model.xs) == len(valid)
    due = [p for p in (2, 4) if p <= len(valid)]
    assert model.refits_at == due + ([len(valid)] if len(valid) not in due and len(valid) >= 2 else [])
    for record, (alpha, beta) in zip(run.trials, model.returned):
        assert record["alpha"] in alpha and record["beta"] in beta
    again = afford.explore("greedy", model=KnnBeta(), config=config, **SMALL)
    assert again.trials == run.trials


def test_a_python_strategy_sees_the_python_models_posteriors():
    model = KnnBeta()
    seen = []

    def strategy(posteriors, candidates, trial, rng):
        alpha, beta = model.returned[-1]
        assert np.array_equal(posteriors.alpha, alpha) and np.array_equal(posteriors.beta, beta)
        seen.append(trial)
        return int(np.argmax(posteriors.mean + 1e-6 * rng.random(len(alpha))))

    afford.explore(strategy, model=model, **SMALL)
    assert seen == list(range(6))


@pytest.mark.parametrize(
    "broken, message",
    [
        ("raises", "trial 3: RuntimeError: broken"),
        ("short", "trial 3: ValueError: posterior: alpha has 1 values"),
        ("negative", "trial 3: ValueError: posterior: beta holds -1"),
    ],
)
def test_a_failing_model_stops_the_run_naming_the_trial(broken, message):
    class Broken(KnnBeta):
        def posterior(self, X):
            alpha, beta = super().posterior(X)
            if len(self.returned) == 4:
                if broken == "raises":
                    raise RuntimeError("broken")
                if broken == "short":
                    return alpha[:1], beta[:1]
                return alpha, -np.ones_like(beta)
            return alpha, beta

    with pytest.raises(afford.ExploreError, match=message) as caught:
        afford.explore("ucb", model=Broken(), **SMALL)
    assert caught.value.trial == 3 and len(caught.value.trials) == 3


def test_a_python_model_is_refused_where_it_cannot_serve(tmp_path):
    with pytest.raises(TypeError, match="it has no posterior"):
        afford.explore("greedy", model=object(), **SMALL)
    with pytest.raises(ValueError, match="out"):
        afford.explore("greedy", model=KnnBeta(), out=tmp_path / "x", **SMALL)
    with pytest.raises(afford.Error, match="noise-aware"):
        afford.explore("greedy", model=KnnBeta(), noise_aware=True, **SMALL)
