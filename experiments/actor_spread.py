"""A SAC actor's exploration spread and its entropy coefficient, for saved models.

    python experiments/actor_spread.py runs/curves/sac_wide_awac_s0/model.zip runs/curves/sac_wide150_s0/model.zip

For each model: the entropy coefficient alpha it ended with, and the median over ``OBSERVATIONS``
standard-normal observations (seed ``SEED``; the actor reads normalised observations, so these are
typical inputs) of its Gaussian's standard deviation before the tanh. Prints one line per model.
Why: the advantage-weighted actor (agents/advantage_weighted.py) takes its spread from the weighted
likelihood, not from SAC's entropy target, and this shows what spread each run explored with.
"""

from __future__ import annotations

import argparse

import numpy as np
import torch

from monorail_env.agents.train import _algorithm

OBSERVATIONS = 256
SEED = 0


def spread(path: str) -> tuple[float, float]:
    """(alpha, the median standard deviation before the tanh) of the SAC model at ``path``."""
    model = _algorithm("sac").load(path, device="cpu")
    obs = np.random.default_rng(SEED).normal(size=(OBSERVATIONS, model.observation_space.shape[0]))
    with torch.no_grad():
        _, log_std, _ = model.actor.get_action_dist_params(torch.as_tensor(obs, dtype=torch.float32))
        alpha = float(torch.exp(model.log_ent_coef.detach())) if model.log_ent_coef is not None \
            else float(model.ent_coef_tensor)
    return alpha, float(log_std.exp().median())


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("models", nargs="+", help="SAC model.zip files (a run's, or a checkpoint's)")
    args = parser.parse_args(argv)
    for path in args.models:
        alpha, std = spread(path)
        print(f"{path}: alpha {alpha:.3g}, spread before the tanh {std:.3f} (median)")


if __name__ == "__main__":
    main()
