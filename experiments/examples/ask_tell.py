"""An ask/tell session driven from outside, with afford's own simulator standing in for a robot:
render the scene, ask the session for a grasp, grasp there, tell the outcome.

    python experiments/examples/ask_tell.py --out runs/ask_tell --strategy thompson \
        --seed 0 --trials 30 [--yaws 4] [--config session.toml]

The folder it writes is the one `afford explore --strategy thompson --seed 0 --trials 30
--out DIR` writes (every file but the stored images, `pending.json` and `meta.json`): the
session draws what the explorer draws, and the env is reset to the explorer's scene of each
trial (`session.scene_seed()`) in the world of the session's
configuration (`session.env_config`). With a robot, replace `env.reset` by the camera and `env.step`
by the arm; the session's calls stay the same. Killed at any point, it resumes with
`--resume`, a decision asked and not told included. Needs the `afford` package.
"""
import argparse
import math

import afford


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", required=True, help="the session folder")
    parser.add_argument("--strategy", default="thompson")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--trials", type=int, default=30)
    parser.add_argument("--yaws", type=int, default=None, help="hand orientations K")
    parser.add_argument("--config", default=None, help="a session config (TOML)")
    parser.add_argument("--resume", action="store_true", help="continue the session in --out")
    args = parser.parse_args()

    session = afford.Session(args.out, strategy=args.strategy, seed=args.seed, trials=args.trials,
                             yaws=args.yaws, config=args.config, resume=args.resume)
    yaws = args.yaws or 1
    env = afford.GraspEnv(config=session.env_config, yaws=yaws)
    while not session.done:
        observation, _ = env.reset(seed=session.scene_seed())
        grasp = session.pending or session.ask(
            observation["rgb"], observation["depth"], observation["mask"], camera=env.camera)
        action = (grasp.u, grasp.v) if yaws == 1 else (grasp.u, grasp.v, round(grasp.yaw * yaws / math.pi))
        _, _, _, _, info = env.step(action)
        record = session.tell(info["success"], info=info)
        print(f"trial {record['trial']}: ({grasp.u}, {grasp.v}) yaw {grasp.yaw:.2f} "
              f"mean {grasp.mean:.2f} -> {'held' if record['success'] else record['reason']}")


if __name__ == "__main__":
    main()
