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

import argparse
import importlib.util
import statistics
import subprocess
import tempfile
import time
from pathlib import Path

import torch

from torchrl_srl.envs.procedural import ProceduralRacingEnv

CAMERA_PATH = "torchrl_srl/envs/procedural/camera.py"


def load_camera_module(rev: str):
    """The camera module as of git revision ``rev``, imported under another name."""
    try:
        source = subprocess.run(
            ["git", "show", f"{rev}:{CAMERA_PATH}"], capture_output=True, text=True, check=True
        ).stdout
    except subprocess.CalledProcessError as err:
        raise SystemExit(f"--base {rev!r}: git show failed: {err.stderr.strip()}") from err
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "camera_base.py"
        path.write_text(source)
        spec = importlib.util.spec_from_file_location("camera_base", path)
        module = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(module)
    return module


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--base", required=True, help="git revision of the other camera")
    parser.add_argument("--track", default="track1")
    parser.add_argument("--batch", type=int, default=64, help="cars per env")
    parser.add_argument("--rounds", type=int, default=20)
    parser.add_argument("--block", type=int, default=50, help="steps per block")
    parser.add_argument("--threads", type=int, default=1, help="torch intra-op threads")
    args = parser.parse_args()
    for name in ("batch", "rounds", "block", "threads"):
        if getattr(args, name) < 1:
            parser.error(f"--{name} must be >= 1, got {getattr(args, name)}")
    torch.set_num_threads(args.threads)
    base = load_camera_module(args.base)

    envs = {}
    for side in ("base", "this"):
        env = ProceduralRacingEnv(args.track, batch_size=args.batch, pixels=True)
        if side == "base":
            env.camera = base.Camera(env.track)
        env.set_seed(0)
        envs[side] = env
    generator = torch.Generator().manual_seed(0)
    actions = torch.randint(0, 6, (256, args.batch), generator=generator)
    tds = {side: env.reset() for side, env in envs.items()}
    steps = dict.fromkeys(envs, 0)

    def run(side: str, n: int) -> None:
        env, td = envs[side], tds[side]
        for _ in range(n):
            td.set("action", actions[steps[side] % len(actions)])
            _, td = env.step_and_maybe_reset(td)
            steps[side] += 1
        tds[side] = td

    for side in envs:  # warm up
        run(side, 2 * args.block)
    times = {side: [] for side in envs}
    for round_ in range(args.rounds):
        for side in ("base", "this") if round_ % 2 == 0 else ("this", "base"):
            start = time.process_time()
            run(side, args.block)
            times[side].append(1e3 * (time.process_time() - start) / args.block)
    print(
        f"{args.track}, B={args.batch} with pixels, {args.rounds} rounds of {args.block} steps, "
        f"{args.threads} thread(s), CPU time"
    )
    for side, label in (("base", f"camera of {args.base}"), ("this", "this checkout's camera")):
        print(f"  {label}: median {statistics.median(times[side]):.3f} ms per step")
    speedup = statistics.median(b / t for b, t in zip(times["base"], times["this"], strict=True))
    print(f"camera_ab_speedup={speedup:.3f}")


if __name__ == "__main__":
    main()
