"""A/B of the stand-in's camera: this checkout's against one from a git revision, in one process.

Two ``ProceduralRacingEnv`` s with B cars and pixels run the same random actions through
``step_and_maybe_reset``; one renders with the camera module of ``--base`` (read with
``git show``), the other with this checkout's. Blocks of ``--block`` steps alternate between
them (order swapped every round), so that both meet the same phases of a shared VM whose speed
drifts within minutes. Prints each side's median ms per step (CPU time) and the last line
``camera_ab_speedup=S``: the median over rounds of base time / this checkout's time (S > 1: this
checkout is faster). The rest of the env is this checkout's on both sides.

Run: ``PYTHONPATH=. python bench/camera_ab.py --base HEAD~1`` (``--help`` for options).
"""

from __future__ import annotations

from ab import ab_parser, interleaved_ms_per_step, load_file_at, parse_ab_args, report

from torchrl_srl.envs.procedural import ProceduralRacingEnv

CAMERA_PATH = "torchrl_srl/envs/procedural/camera.py"


def main() -> None:
    args = parse_ab_args(ab_parser(__doc__, "camera", rounds=20, block=50))
    base = load_file_at(args.base, CAMERA_PATH, "camera_base")
    envs = {}
    for side in ("base", "this"):
        env = ProceduralRacingEnv(args.track, batch_size=args.batch, pixels=True)
        if side == "base":
            env.camera = base.Camera(env.track)
        envs[side] = env
    times = interleaved_ms_per_step(envs, args)
    labels = {"base": f"camera of {args.base}", "this": "this checkout's camera"}
    report(args, times, labels, "camera_ab_speedup")


if __name__ == "__main__":
    main()
