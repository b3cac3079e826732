"""TorchRL's ``SACLoss`` on a shared embedding, with the actor's loss kept off the encoder."""

from __future__ import annotations

from tensordict import TensorDictBase
from tensordict.utils import NestedKey
from torchrl.objectives import SACLoss

from torchrl_srl.envs.constants import EMBEDDING_KEY


class EmbeddingSACLoss(SACLoss):
    """``SACLoss`` whose actor and critics read an embedding written once per batch (by
    :class:`~torchrl_srl.objectives.SRLLoss`'s transition encoder), unchanged but for one point:

    the actor loss, alpha * log pi(a|s) - min_i Q_i(s, a) with a ~ pi(.|s), sees the embedding
    **detached**. Through both pi and Q it would otherwise move the encoder towards states where
    the (detached) critics happen to be high, i.e. inflate Q by changing s rather than a. So the
    encoder is shaped by the critics' TD loss and the SRL terms only, as in SAC on learned
    features (SAC-AE, Yarats et al. 2021; DrQ). The TD target is computed under ``no_grad`` by
    SACLoss already. Every other key and argument is SACLoss's.

    Args:
        embedding_key: where the embedding is (the actor's and the critics' input).
    """

    def __init__(self, *args, embedding_key: NestedKey = EMBEDDING_KEY, **kwargs) -> None:
        super().__init__(*args, **kwargs)
        self.embedding_key = embedding_key

    def actor_loss(self, tensordict: TensorDictBase):
        detached = tensordict.copy()
        detached.set(self.embedding_key, tensordict.get(self.embedding_key).detach())
        return super().actor_loss(detached)
