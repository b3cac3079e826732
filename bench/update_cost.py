"""Time per update at batch 16: TorchRL losses vs plain PyTorch, all three modalities or any subset.

Three methods, each next to a plain PyTorch implementation of the same maths (same nn.Module
layers called on tensors, no tensordict, no parameter swapping) timed in the same run:

- rl:  double DQN (eq. 2) with a target encoder and Q head, hard target update.
- sim: eq. (9), DQN plus the seven SRL terms on one encoder.
- alt: one SRL-phase update (eq. 10: Q-fix plus the SRL terms) plus one RL-phase update.
       The Q-fix snapshot is taken once per SRL phase (hundreds of updates); its cost per
       experience is printed separately and not included.

Each update is forward (loss), backward, Adam step (and the target update for DQN). Short rounds
of the two implementations alternate; the ratio is the median over rounds of torchrl/plain, per
torch thread count and with/without torch.compile of the loss function. The last line is the default
configuration (first --threads value, eager):

    rl/plain=R.RR sim/plain=S.SS alt/plain=A.AA

Usage: PYTHONPATH=. python bench/update_cost.py [--threads 1 2] [--compile off|on|both]
       [--clock wall|cpu] [--methods rl sim alt] [--rounds 31] [--per-round 5]
       [--modalities track car]
"""

from __future__ import annotations

import argparse
import copy
import statistics
import time

import torch
import torch.nn.functional as F

from torchrl_srl.envs.constants import OBSERVATION_KEYS
from torchrl_srl.envs.specs import make_observation_spec
from torchrl_srl.methods.updater import Updater
from torchrl_srl.modules import make_srl_model
from torchrl_srl.modules.heads import RECONSTRUCTION_TARGETS
from torchrl_srl.modules.model import SRLModel
from torchrl_srl.objectives import (
    PAPER_GAMMA,
    PAPER_TERMS,
    QFixLoss,
    sum_losses,
    supported_terms,
)

BATCH = 16
LR = 3e-4  # appendix
HARD_UPDATE = 50
STAGES = ("forward", "backward", "step")
METHODS = ("rl", "sim", "alt")


def make_batch(batch: int, seed: int = 0, modalities=OBSERVATION_KEYS):
    torch.manual_seed(seed)
    flags = {m: m in modalities for m in OBSERVATION_KEYS}
    spec = make_observation_spec((batch,), state=False, **flags)
    td = spec.rand()
    td["next"] = spec.rand()
    td["action"] = torch.randint(0, 6, (batch,))
    td["next", "reward"] = torch.randn(batch, 1)
    td["next", "done"] = torch.zeros(batch, 1, dtype=torch.bool)
    td["next", "terminated"] = torch.rand(batch, 1) < 0.1
    td["index"] = torch.randperm(20_000)[:batch]
    return td


# --- TorchRL ---------------------------------------------------------------------------------
class TorchRLImpl:
    """The library path as training runs it: the losses, optimiser and target updater of
    :class:`~torchrl_srl.methods.Updater` (``DoubleDQNLoss`` on ``SRLModel.q_network``,
    ``SRLLoss`` for eq. 9/10)."""

    def __init__(self, model: SRLModel, method: str, compile_loss: bool):
        terms = supported_terms(PAPER_TERMS, model) if method != "rl" else ()
        self.updater = Updater(
            model, method, terms=terms, lr=LR, target_update_interval=HARD_UPDATE
        )
        u = self.updater
        losses = {"rl": [u.rl_loss], "sim": [u.sim_loss], "alt": [u.srl_phase_loss, u.rl_loss]}
        self.phases = [lambda td, loss=loss: sum_losses(loss(td)) for loss in losses[method]]
        # The target network is stepped after RL updates only (Updater.run).
        self.rl_phase = [loss is not u.srl_phase_loss for loss in losses[method]]
        if compile_loss:
            self.phases = [torch.compile(p) for p in self.phases]

    def prepare(self, td):
        if self.rl_phase != [True]:
            self.updater.qfix.snapshot_(td)
        return td

    def step(self, phase: int):
        self.updater.optimizer.step()
        self.updater.optimizer.zero_grad(set_to_none=True)
        if self.rl_phase[phase]:
            self.updater.target_updater.step()


# --- plain PyTorch ---------------------------------------------------------------------------
class PlainImpl:
    """The same maths on tensors: encoders, heads and target copies called directly, for the
    model's modalities (the SRL terms: the auto-encoders of its decoders and the others)."""

    def __init__(self, model: SRLModel, method: str, compile_loss: bool):
        self.modalities = model.encoder.modalities
        self.encoders = list(model.encoder.encoders.values())
        self.q = model.q_head.module
        self.target_encoders = copy.deepcopy(self.encoders)
        self.target_q = copy.deepcopy(self.q)
        for p in [*self.target_q.parameters()] + [
            p for e in self.target_encoders for p in e.parameters()
        ]:
            p.requires_grad_(False)
        self.decoders = {m: decoder.module for m, decoder in model.decoders.items()}
        self.reward = model.reward_head.module
        self.forward_dyn = model.forward_head.module
        self.inverse = model.inverse_head.module
        self.snapshot = None
        self.updates = 0
        if method == "rl":
            self.phases = [self.rl_loss]
        elif method == "sim":
            self.phases = [self.sim_loss]
        else:
            self.phases = [self.srl_phase_loss, self.rl_loss]
        # foreach, as the Updater's (on CPU torch's default is the per-tensor loop).
        self.optim = torch.optim.Adam(model.parameters(), lr=LR, foreach=True)
        if compile_loss:
            self.phases = [torch.compile(p) for p in self.phases]

    @staticmethod
    def embed(encoders, observations):
        return sum(e(o) for e, o in zip(encoders, observations, strict=True)) / len(encoders)

    def td_error(self, emb, next_emb_online, b):
        q_taken = self.q(emb).gather(1, b["action"][:, None]).squeeze(1)
        with torch.no_grad():
            if next_emb_online is None:
                next_emb_online = self.embed(self.encoders, b["next_obs"])
            next_action = self.q(next_emb_online).argmax(1, keepdim=True)
            next_emb = self.embed(self.target_encoders, b["next_obs"])
            next_q = self.target_q(next_emb).gather(1, next_action).squeeze(1)
            target = b["reward"] + PAPER_GAMMA * (~b["terminated"]).float() * next_q
        return (q_taken - target).pow(2).mean()

    def rl_loss(self, b):
        return self.td_error(self.embed(self.encoders, b["obs"]), None, b)

    def both(self, b):
        obs = [torch.cat(pair) for pair in zip(b["obs"], b["next_obs"], strict=True)]
        emb, next_emb = self.embed(self.encoders, obs).split(BATCH)
        return emb, next_emb

    def srl_terms(self, emb, next_emb, b):
        a = b["action"]
        autoencoding = sum(
            (decoder(emb) - b["targets"][m]).pow(2).flatten(1).sum(1).mean()
            for m, decoder in self.decoders.items()
        )
        reward = (self.reward(emb, a, next_emb).squeeze(1) - b["reward"]).pow(2)
        slow = (next_emb - emb).pow(2).sum(1)
        index = b["index"]
        keep = torch.ones(BATCH, BATCH, dtype=torch.bool).triu_(1)
        keep &= (index[:, None] - index[None, :]).abs() > 1
        sq = (emb[:, None] - emb[None]).pow(2).sum(-1)
        dist = torch.where(keep, sq, torch.ones_like(sq)).sqrt()
        div = torch.where(keep, torch.exp(-dist), torch.zeros_like(dist)).sum() / keep.sum()
        inv = F.cross_entropy(self.inverse(emb, next_emb), a)
        fwd = (self.forward_dyn(emb, a) - next_emb).pow(2).sum(1)
        return autoencoding + reward.mean() + slow.mean() + div + inv + fwd.mean()

    def sim_loss(self, b):
        emb, next_emb = self.both(b)
        return self.td_error(emb, next_emb.detach(), b) + self.srl_terms(emb, next_emb, b)

    def srl_phase_loss(self, b):
        emb, next_emb = self.both(b)
        qfix = (self.q(emb) - self.snapshot[b["snapshot_index"]]).pow(2).sum(1).mean()
        return qfix + self.srl_terms(emb, next_emb, b)

    def prepare(self, td):
        b = {
            "obs": [td[m] for m in self.modalities],
            "next_obs": [td["next", m] for m in self.modalities],
            "action": td["action"],
            "reward": td["next", "reward"].squeeze(1),
            "terminated": td["next", "terminated"].squeeze(1),
            "index": td["index"],
            "targets": {m: RECONSTRUCTION_TARGETS[m](td[m]) for m in self.decoders},
            "snapshot_index": torch.arange(BATCH),
        }
        with torch.no_grad():
            self.snapshot = self.q(self.embed(self.encoders, b["obs"]))
        return b

    def step(self, phase: int):
        self.optim.step()
        self.optim.zero_grad(set_to_none=True)
        self.updates += 1
        if self.updates % HARD_UPDATE == 0:
            for target, online in zip(
                [*self.target_encoders, self.target_q], [*self.encoders, self.q], strict=True
            ):
                target.load_state_dict(online.state_dict())


#: --clock: wall time, or the CPU time of the process (all its threads), which a shared machine's
#: other load disturbs less (a preempted update does not count the time it waits).
CLOCKS = {"wall": time.perf_counter, "cpu": time.process_time}


def run_updates(impl, batch, n: int, clock, stages: dict[str, float] | None = None) -> float:
    """Mean seconds per update over n updates (each phase: forward, backward, step)."""
    start = clock()
    for _ in range(n):
        for index, phase in enumerate(impl.phases):
            t0 = clock()
            loss = phase(batch)
            t1 = clock()
            loss.backward()
            t2 = clock()
            impl.step(index)
            t3 = clock()
            if stages is not None:
                for name, dt in zip(STAGES, (t1 - t0, t2 - t1, t3 - t2), strict=True):
                    stages[name] += dt
    return (clock() - start) / n


def measure(method: str, compile_loss: bool, rounds: int, per_round: int, clock, modalities):
    torch.manual_seed(0)
    base = make_srl_model(modalities)
    impls = {
        "torchrl": TorchRLImpl(copy.deepcopy(base), method, compile_loss),
        "plain": PlainImpl(copy.deepcopy(base), method, compile_loss),
    }
    td = make_batch(BATCH, modalities=modalities)
    batches = {name: impl.prepare(td.clone()) for name, impl in impls.items()}
    warmup = 3 if compile_loss else 1
    for name, impl in impls.items():
        run_updates(impl, batches[name], warmup * per_round, clock)
    times = {name: [] for name in impls}
    stages = {name: dict.fromkeys(STAGES, 0.0) for name in impls}
    for _ in range(rounds):
        for name, impl in impls.items():
            times[name].append(run_updates(impl, batches[name], per_round, clock, stages[name]))
    medians = {name: statistics.median(t) for name, t in times.items()}
    # Each round's ratio pairs two runs adjacent in time, which cancels slow drifts in the load
    # of a shared machine better than a ratio of medians.
    ratio = statistics.median(a / b for a, b in zip(times["torchrl"], times["plain"], strict=True))
    n = rounds * per_round
    breakdown = {name: {k: v / n for k, v in s.items()} for name, s in stages.items()}
    return medians, ratio, breakdown


def snapshot_cost(modalities, experiences: int = 512) -> float:
    model = make_srl_model(modalities)
    qfix = QFixLoss(model.q_network)
    td = make_batch(experiences, modalities=modalities)
    qfix.snapshot_(td)
    start = time.perf_counter()
    qfix.snapshot_(td)
    return (time.perf_counter() - start) / experiences


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--threads", type=int, nargs="+", default=[1, 2])
    parser.add_argument("--compile", choices=("off", "on", "both"), default="both")
    parser.add_argument("--rounds", type=int, default=31)
    parser.add_argument("--per-round", type=int, default=5)
    parser.add_argument("--methods", nargs="+", choices=METHODS, default=list(METHODS))
    parser.add_argument("--clock", choices=tuple(CLOCKS), default="wall")
    parser.add_argument(
        "--modalities", nargs="+", choices=OBSERVATION_KEYS, default=list(OBSERVATION_KEYS)
    )
    args = parser.parse_args()
    compiles = {"off": [False], "on": [True], "both": [False, True]}[args.compile]
    default_ratios = None
    print(
        f"batch {BATCH}, {'+'.join(args.modalities)}, {args.clock} clock; ms: median over {args.rounds} interleaved rounds of "
        f"{args.per_round} updates; ratio: median of the rounds' torchrl/plain"
    )
    print(
        f"{'threads':>7} {'compile':>7} {'method':>6} {'torchrl ms':>10} {'plain ms':>9} "
        f"{'ratio':>6}   torchrl fwd/bwd/step ms | plain fwd/bwd/step ms"
    )
    for threads in args.threads:
        torch.set_num_threads(threads)
        for compile_loss in compiles:
            ratios = {}
            for method in args.methods:
                medians, ratio, parts = measure(
                    method,
                    compile_loss,
                    args.rounds,
                    args.per_round,
                    CLOCKS[args.clock],
                    tuple(args.modalities),
                )
                ratios[method] = ratio
                split = " | ".join(
                    "/".join(f"{parts[n][s] * 1e3:.2f}" for s in STAGES) for n in medians
                )
                print(
                    f"{threads:>7} {'on' if compile_loss else 'off':>7} {method:>6} "
                    f"{medians['torchrl'] * 1e3:>10.2f} {medians['plain'] * 1e3:>9.2f} "
                    f"{ratio:>6.2f}   {split}",
                    flush=True,
                )
            if default_ratios is None:
                default_ratios = ratios
    torch.set_num_threads(args.threads[0])
    print(
        f"Q-fix snapshot: {snapshot_cost(tuple(args.modalities)) * 1e3:.3f} ms per pre-drawn experience (once per phase)"
    )
    print(f"(last line: threads={args.threads[0]}, compile={'on' if compiles[0] else 'off'})")
    print(" ".join(f"{m}/plain={r:.2f}" for m, r in default_ratios.items()))


if __name__ == "__main__":
    main()
