"""Env steps per CPU-second of the whole training loop, per method, optionally against a git
revision's loop in the same process.

Each run is the library's own ``train()`` (the recipes' config: pixels+track+car on the stand-in,
one car, 1 thread; ``--set`` changes it on both sides, e.g. ``--set 'env.modalities=[track,car]'``
for the vector-only setting or ``--set tracks=torcs`` for real TORCS, and ``--this`` on this
checkout's side alone) with evaluation and checkpoints pushed past the end of the run. Its collector
(``make_collector``'s, or TorchRL's ``Collector`` in loops before it) is wrapped so that, once a chunk's updates are done, the run can hand the turn to another run
at a block boundary: after ``--warmup`` random steps, the replay warm-up (``buffer.min_size``),
the coefficient calibration and one more untimed block, each run times ``--rounds`` blocks of at
least ``--block`` env steps (chunks are whole episodes). With ``--base REV`` the same loop of
that revision (``git archive``, its modules moved aside in ``sys.modules`` and put back for its
turns) runs in a second thread, the two runs taking turns block by block (order swapped every
round), so that both meet the same phases of a shared VM whose speed drifts within seconds.
Only the run whose turn it is does any work, so the process's CPU time over a block is that
run's.

Prints per method and side the env steps per CPU-second (median over blocks, with the range),
the share of that CPU time spent in ``Updater.run`` and the CPU seconds before the first timed
block (set-up, warm-up, calibration and, with ``compile=true``, compilation); then the compute
bound: the same update's forward, backward and Adam step alone as plain PyTorch at the same
batch on the config's sensors (``bench/update_cost.py``'s ``PlainImpl``: for track+car the two
MLP encoders averaged, the Q head, double DQN with a target network, Adam foreach, plus the SRL
terms for sim and alt), as env steps per CPU-second at the config's update-to-data ratio, and
this checkout's loop as a share of it, with the update's own CPU time per update against the
plain one. With ``--base`` the last line
is ``rl_speedup=X sim_speedup=Y alt_speedup=Z``: per method the median over rounds of this
checkout's rate / the base's in the same round.

Run: ``PYTHONPATH=. python bench/training_rate.py --base dc66774`` (``--help`` for options;
``--this compile=true`` changes this checkout's config only).
"""

from __future__ import annotations

import argparse
import contextlib
import importlib
import statistics
import sys
import tempfile
import threading
import time
from pathlib import Path

import torch
from ab import Revision
from hydra import compose, initialize_config_dir

METHODS = ("rl", "sim", "alt")
#: Where ``train()`` lives: the current layout first, then the one before ``training/``.
LOOP_MODULES = ("torchrl_srl.training.loop", "torchrl_srl.integration.training")
#: Where the current layout's ``train()`` builds its run: the ``Run`` (its collector) and the
#: agent (the method registry); a loop before them built everything itself.
RUN_MODULES = ("torchrl_srl.training.run", "torchrl_srl.training.agent")
CONFIG_DIR = "recipes/config"
#: Far beyond any run of this bench: no evaluation, no checkpoint, no end by budget.
NEVER = 10**9


def _exists(root: Path, name: str) -> bool:
    return (root / (name.replace(".", "/") + ".py")).exists()


def loop_module_name(root: Path) -> str:
    """The dotted name of the module holding ``train()`` in the checkout at ``root``."""
    for name in LOOP_MODULES:
        if _exists(root, name):
            return name
    raise SystemExit(f"no training loop at {root}: looked for {LOOP_MODULES}")


def run_config(root: Path, method: str, args: argparse.Namespace, extra: list[str]):
    """The recipe config of ``method`` as of the checkout at ``root``, set up for timing."""
    overrides = [
        f"total_steps={NEVER}",
        f"eval.interval_steps={NEVER}",
        f"checkpoint.interval_steps={NEVER}",
        "checkpoint.include_replay_buffer=false",
        "logger.progress_bar=false",
        f"collector.init_random_steps={args.warmup}",
        f"threads={args.threads}",
        *extra,
    ]
    with initialize_config_dir(str((root / CONFIG_DIR).resolve()), version_base="1.3"):
        return compose(config_name=f"{method}_torcs", overrides=overrides)


class Pacer:
    """Counts one run's env steps and hands the turn back at block boundaries.

    The run's thread calls :meth:`chunk_done` each time its loop asks for the next chunk (the
    previous chunk's updates are done); the scheduler calls :meth:`turn` to let it run one block.
    """

    def __init__(self, first_block_at: int, block: int, blocks: int) -> None:
        self.block, self.blocks = block, blocks
        self.steps = 0
        self.target = first_block_at
        self.timed = -1  # blocks timed so far; -1 during the warm-up
        # (steps, cpu s, update cpu s, of which replay sampling)
        self.records: list[tuple[int, float, float, float]] = []
        self.update_s = self.sample_s = 0.0
        self.warmup_s = 0.0
        self.error: BaseException | None = None
        self._go, self._done = threading.Event(), threading.Event()
        self._start = (0, 0.0, (0.0, 0.0))

    def chunk_done(self, steps: int) -> bool:
        """Counts a chunk; at a block boundary waits for the next turn. False: stop the run."""
        self.steps += steps
        if self.steps < self.target:
            return True
        now = time.process_time()
        if self.timed < 0:
            self.warmup_s = now - self._start[1]
        else:
            steps0, cpu0, update0 = self._start
            self.records.append(
                (
                    self.steps - steps0,
                    now - cpu0,
                    self.update_s - update0[0],
                    self.sample_s - update0[1],
                )
            )
        self.timed += 1
        self._done.set()
        if self.timed == self.blocks:
            return False
        self._go.wait()
        self._go.clear()
        self.target = self.steps + self.block
        self._start = (self.steps, time.process_time(), (self.update_s, self.sample_s))
        return True

    def run(self, train, cfg, run_dir: str) -> None:
        """The thread's body: one training run, its errors kept for the scheduler."""
        self._start = (0, time.process_time(), (0.0, 0.0))
        try:
            train(cfg, run_dir)
            if self.timed < self.blocks:
                raise RuntimeError(f"the run ended after {self.steps} env steps, before its blocks")
        except BaseException as err:  # re-raised by the scheduler
            self.error = err
            self._done.set()

    def turn(self, thread: threading.Thread) -> None:
        """Let the run go on for one block (the first call: start it) and wait for its end."""
        if thread.ident is None:
            thread.start()
        else:
            self._go.set()
        self._done.wait()
        self._done.clear()
        if self.error is None and self.timed == self.blocks:
            thread.join()  # the run winds down (model.pt, shutdown) in its own turn
        if self.error is not None:
            raise RuntimeError("a training run failed") from self.error


def updater_class(side: Side, method: str) -> type:
    """The class whose ``run`` the side's ``train()`` calls for ``method``: the one its method
    registry names, or (loops before that) the loop module's ``Updater``."""
    methods = getattr(side.builder("METHODS"), "METHODS", None)
    if methods is not None and hasattr(methods.get(method), "updater"):
        return methods.get(method).updater
    return side.loop.Updater


def timed(method, pacer: Pacer, total: str):
    """``method`` (of an updater class), adding its CPU time to ``pacer.<total>``."""

    def timed_method(self, *args, **kwargs):
        start = time.process_time()
        try:
            return method(self, *args, **kwargs)
        finally:
            setattr(pacer, total, getattr(pacer, total) + time.process_time() - start)

    return timed_method


def paced(collectors: dict, pacer: Pacer) -> dict:
    """Replacements for a loop module's collector (pauses at block boundaries), to be set as
    the module's attributes for one run. ``collectors`` holds either the module's
    ``make_collector`` (the current loop) or ``Collector`` (TorchRL's, as loops before
    ``make_collector`` used it)."""

    def pause_after_chunks(chunks):
        for batch in chunks:
            yield batch
            if not pacer.chunk_done(batch.numel()):
                return

    replaced = {}
    if "make_collector" in collectors:

        class PacedChunks:
            def __init__(self, collector) -> None:
                self.collector = collector

            def __iter__(self):
                return pause_after_chunks(iter(self.collector))

            def shutdown(self) -> None:
                self.collector.shutdown()

        def make_collector(*args, **kwargs):
            return PacedChunks(collectors["make_collector"](*args, **kwargs))

        replaced["make_collector"] = make_collector
    else:

        class PacedCollector(collectors["Collector"]):
            def __iter__(self):
                return pause_after_chunks(super().__iter__())

        replaced["Collector"] = PacedCollector
    return replaced


class Side:
    """One checkout's training loop: its ``train`` module, config root and (for a base) the
    :class:`Revision` whose modules must be active while it runs."""

    def __init__(self, label: str, root: Path, revision: Revision | None = None) -> None:
        self.label, self.root, self.revision = label, root, revision
        name = loop_module_name(root)
        names = [name, *(other for other in RUN_MODULES if _exists(root, other))]
        if revision:
            loaded = revision.load(names)
        else:
            loaded = {other: importlib.import_module(other) for other in names}
        self.loop = loaded[name]
        #: the modules ``train()`` builds its run with, the run's own first
        self.modules = [loaded[other] for other in names[1:]] + [self.loop]

    def builder(self, attribute: str):
        """The module whose ``attribute`` ``train()`` uses (the loop's where none has it)."""
        return next((m for m in self.modules if hasattr(m, attribute)), self.loop)

    def active(self):
        return self.revision.active() if self.revision else contextlib.nullcontext()


def time_method(method: str, sides: list[Side], args, folder: Path) -> dict[str, Pacer]:
    """Both sides' runs of ``method``, interleaved block by block."""
    pacers, threads, saved = {}, {}, {}
    for side in sides:
        extra = [*args.set, *(args.this if side.label == "this" else [])]
        cfg = run_config(side.root, method, args, extra)
        first = max(cfg.collector.init_random_steps, cfg.buffer.min_size) + args.block
        pacer = pacers[side.label] = Pacer(first, args.block, args.rounds)
        updater = updater_class(side, method)
        builder = side.builder("make_collector")
        collector = "make_collector" if hasattr(builder, "make_collector") else "Collector"
        # (object, attribute, its own value or None where it inherits one), to put back after.
        # The updater's run and, where it has one (BaseUpdater.sample), its replay sampling.
        timings = {"run": "update_s", "sample": "sample_s"}
        timings = {name: total for name, total in timings.items() if hasattr(updater, name)}
        saved[side.label] = [
            (builder, collector, getattr(builder, collector)),
            *((updater, name, vars(updater).get(name)) for name in timings),
        ]
        for name, total in timings.items():
            setattr(updater, name, timed(getattr(updater, name), pacer, total))
        # train() looks the collector up as it builds the run, in the run's first turn.
        replaced = paced({collector: getattr(builder, collector)}, pacer)
        for name, wrapper in replaced.items():
            setattr(builder, name, wrapper)
        run_dir = str(folder / f"{method}-{side.label}")
        threads[side.label] = threading.Thread(
            target=pacer.run, args=(side.loop.train, cfg, run_dir), daemon=True
        )
    # Each run draws from torch's global generator as if it ran alone (its state is swapped at
    # every turn), so that two runs of the same maths collect the same episodes.
    generators = {side.label: torch.get_rng_state() for side in sides}
    try:
        for round_ in range(-1, args.rounds):  # round -1: each run's set-up and warm-up
            for side in sides if round_ % 2 else sides[::-1]:
                torch.set_rng_state(generators[side.label])
                with side.active():
                    pacers[side.label].turn(threads[side.label])
                generators[side.label] = torch.get_rng_state()
    finally:
        for side in sides:
            for owner, name, value in saved[side.label]:
                if value is None:
                    delattr(owner, name)
                else:
                    setattr(owner, name, value)
    return pacers


def plain_update_s(
    method: str, modalities: tuple[str, ...], repeats: int = 7, per_repeat: int = 10
) -> float:
    """CPU seconds of one update of ``method`` on ``modalities`` as plain PyTorch (median over
    repeats)."""
    from update_cost import BATCH, PlainImpl, make_batch, run_updates

    from torchrl_srl.modules import make_srl_model

    torch.manual_seed(0)
    impl = PlainImpl(make_srl_model(modalities), method, compile_loss=False)
    batch = impl.prepare(make_batch(BATCH, modalities=modalities))
    run_updates(impl, batch, per_repeat, time.process_time)
    return statistics.median(
        run_updates(impl, batch, per_repeat, time.process_time) for _ in range(repeats)
    )


def rates(pacer: Pacer) -> list[float]:
    return [steps / cpu_s for steps, cpu_s, *_ in pacer.records]


def update_s_per_update(pacer: Pacer, updates_per_step: float, column: int = 2) -> float:
    """CPU seconds in ``Updater.run`` per update (``column=3``: of which replay sampling),
    over the timed blocks."""
    steps = sum(r[0] for r in pacer.records)
    return sum(r[column] for r in pacer.records) / (steps * updates_per_step)


def rest_s_per_step(pacer: Pacer) -> float:
    """CPU seconds per env step outside ``Updater.run`` (acting, env step, replay, records)."""
    steps = sum(r[0] for r in pacer.records)
    return sum(r[1] - r[2] for r in pacer.records) / steps


def summary(method: str, side: str, pacer: Pacer) -> str:
    per_block = rates(pacer)
    steps = sum(r[0] for r in pacer.records)
    update_share = sum(r[2] for r in pacer.records) / sum(r[1] for r in pacer.records)
    return (
        f"{method:>4} {side:>5}: {statistics.median(per_block):6.1f} env steps/CPU-s "
        f"[{min(per_block):.1f}-{max(per_block):.1f}] over {len(per_block)} blocks, {steps} steps; "
        f"updates {100 * update_share:.0f}% of the loop; {pacer.warmup_s:.1f} CPU-s before"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--base", help="git revision whose training loop runs alongside")
    parser.add_argument("--methods", nargs="+", choices=METHODS, default=list(METHODS))
    parser.add_argument("--rounds", type=int, default=5, help="timed blocks per run")
    parser.add_argument("--block", type=int, default=100, help="env steps per block (at least)")
    parser.add_argument("--warmup", type=int, default=300, help="random env steps at the start")
    parser.add_argument("--threads", type=int, default=1, help="the config's threads")
    parser.add_argument(
        "--set", action="append", default=[], metavar="KEY=VALUE", help="both sides' config"
    )
    parser.add_argument(
        "--this", action="append", default=[], metavar="KEY=VALUE", help="this side's config"
    )
    args = parser.parse_args()
    for name in ("rounds", "block", "warmup", "threads"):
        if getattr(args, name) < 1:
            parser.error(f"--{name} must be >= 1, got {getattr(args, name)}")
    # train() sets its own thread's count; this one times the plain-PyTorch bound.
    torch.set_num_threads(args.threads)
    here = Path(__file__).resolve().parent.parent
    with tempfile.TemporaryDirectory(prefix="training_rate_") as folder:
        folder = Path(folder)
        sides = []
        if args.base:
            revision = Revision(args.base, folder / "base", [CONFIG_DIR])
            sides.append(Side("base", revision.folder, revision))
        sides.append(Side("this", here))
        setting = run_config(here, args.methods[0], args, [*args.set, *args.this])
        print(
            f"train() of {' and '.join(s.label for s in sides)}; "
            f"{'+'.join(setting.env.modalities)}, {setting.env.backend} {setting.env.train_track}, "
            f"{setting.env.num_envs} car(s), {args.threads} thread(s), {args.rounds} blocks of "
            f">= {args.block} env steps after {args.warmup} random steps; CPU time; config "
            f"changes of both sides: {args.set}, of this side: {args.this}"
        )
        speedups = {}
        for method in args.methods:
            pacers = time_method(method, sides, args, folder)
            for side in sides:
                print(summary(method, side.label, pacers[side.label]), flush=True)
            cfg = run_config(here, method, args, [*args.set, *args.this])
            updates_per_step = cfg.buffer.sample_reuse / cfg.buffer.batch_size
            plain_s = plain_update_s(method, tuple(cfg.env.modalities))
            bound = 1 / (plain_s * updates_per_step)
            this = statistics.median(rates(pacers["this"]))
            update_s = update_s_per_update(pacers["this"], updates_per_step)
            sample_s = update_s_per_update(pacers["this"], updates_per_step, column=3)
            print(
                f"{method:>4} bound: {bound:6.1f} env steps/CPU-s with plain-PyTorch updates "
                f"alone ({updates_per_step:g} per step); this loop at {100 * this / bound:.0f}%; "
                f"update {1e3 * update_s:.2f} ms against plain {1e3 * plain_s:.2f} ms "
                f"({update_s / plain_s:.2f}x; {1e3 * sample_s:.2f} ms of it replay sampling, "
                f"which plain does not do: {(update_s - sample_s) / plain_s:.2f}x without), the "
                f"rest of the loop {1e3 * rest_s_per_step(pacers['this']):.2f} ms per env step"
            )
            if args.base:
                ratios = [
                    t / b for t, b in zip(rates(pacers["this"]), rates(pacers["base"]), strict=True)
                ]
                speedups[method] = statistics.median(ratios)
                print(
                    f"{method:>4} this/base: {speedups[method]:.3f} "
                    f"[{min(ratios):.3f}-{max(ratios):.3f}]",
                    flush=True,
                )
    if speedups:
        print(" ".join(f"{m}_speedup={s:.3f}" for m, s in speedups.items()))


if __name__ == "__main__":
    sys.exit(main())
