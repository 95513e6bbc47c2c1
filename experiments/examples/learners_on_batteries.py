"""Learners compared on exported batteries, as docs/results.md's "Why the smoothed Beta loses
with the turning hand" measured them.

Each seed draws an explorer-like training set from the `known` battery (n candidates at random,
with replacement, each with a Bernoulli outcome from its Monte-Carlo truth), fits a model with
`afford learner fit` (any extra arguments are passed on: `--standardize --restarts 2 --max-iter
200` is the explorer's smoothed Beta, `--model bayes-logistic` the logistic one) and scores it
with `afford eval` on the comparison's batteries. `--groups object` fits the smoothed Beta
leaving one object out instead of one point.

    afford battery export --config C.toml --cache CACHE --out EXPORT
    python experiments/examples/learners_on_batteries.py --export EXPORT --config C.toml \
        --cache CACHE --tag sb --n 200 --seeds 8 -- --standardize --restarts 2 --max-iter 200

Needs numpy. Prints one line per seed and the mean with its standard error.
"""
import argparse
import csv
import json
import os
import subprocess
import sys

import numpy as np


def battery(export, name):
    folder = os.path.join(export, name)
    rows = list(csv.DictReader(open(os.path.join(folder, "candidates.csv"))))
    return (
        np.load(os.path.join(folder, "descriptors.npy")),
        np.load(os.path.join(folder, "truth.npy")),
        rows,
        np.array([r["invalid"] not in ("0", "false", "") for r in rows]),
    )


def write_training(path, x, y):
    with open(path, "w") as f:
        f.write(",".join([f"x{i}" for i in range(x.shape[1])] + ["successes", "failures"]) + "\n")
        for xi, yi in zip(x, y):
            f.write(",".join(repr(float(v)) for v in xi) + f",{yi},{1 - yi}\n")


def main():
    cli = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    cli.add_argument("--afford", default="target/release/afford")
    cli.add_argument("--export", required=True, help="an `afford battery export` folder")
    cli.add_argument("--config", required=True, help="the comparison config it came from")
    cli.add_argument("--cache", required=True, help="its battery cache")
    cli.add_argument("--channels", default="saturation,depth")
    cli.add_argument("--out", default="runs/learners")
    cli.add_argument("--tag", required=True)
    cli.add_argument("--n", type=int, default=200)
    cli.add_argument("--seeds", type=int, default=8)
    cli.add_argument("--groups", choices=["object", "scene"])
    args, fit_args = cli.parse_known_args()
    fit_args = [a for a in fit_args if a != "--"]
    x_all, p_all, rows, invalid = battery(args.export, "known")
    scores = []
    for seed in range(args.seeds):
        rng = np.random.default_rng(seed)
        pick = rng.choice(np.flatnonzero(~invalid), size=args.n, replace=True)
        y = (rng.random(args.n) < p_all[pick]).astype(int)
        work = os.path.join(args.out, f"{args.tag}_{seed}")
        os.makedirs(work, exist_ok=True)
        write_training(os.path.join(work, "train.csv"), x_all[pick], y)
        extra = list(fit_args)
        if args.groups:
            with open(os.path.join(work, "groups.csv"), "w") as f:
                f.write("group\n" + "".join(rows[i][args.groups] + "\n" for i in pick))
            extra += ["--groups", os.path.join(work, "groups.csv")]
        model = os.path.join(work, "model.json")
        subprocess.run(
            [args.afford, "learner", "fit", "--train", os.path.join(work, "train.csv"),
             "--out", model, *extra],
            check=True, stdout=subprocess.DEVNULL,
        )
        # A model fitted from a CSV knows no channels; the batteries' descriptors have these.
        fitted = json.load(open(model))
        fitted["channels"] = args.channels.split(",")
        json.dump(fitted, open(model, "w"))
        evaluated = subprocess.run(
            [args.afford, "eval", "--model", model, "--config", args.config, "--cache", args.cache],
            check=True, capture_output=True, text=True,
        )
        metrics = json.loads(evaluated.stdout)
        scores.append(metrics["eval/novel/greedy_p"])
        print(args.tag, seed, *(f"{k}={metrics[k]:.3f}" for k in sorted(metrics)), flush=True)
    scores = np.array(scores)
    print(f"{args.tag} n={args.n}: eval/novel/greedy_p {scores.mean():.3f} "
          f"± {scores.std(ddof=1) / np.sqrt(len(scores)):.3f} (mean ± se over {len(scores)} seeds)")


if __name__ == "__main__":
    sys.exit(main())
