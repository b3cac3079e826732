"""The Q-network on tensors writes what the network writes, bitwise, or declines."""

import pytest
import torch
from tensordict.nn import TensorDictSequential
from torchrl.modules import QValueModule

from torchrl_srl.envs.specs import random_transitions
from torchrl_srl.modules import make_srl_model, reading_embedding
from torchrl_srl.modules.model import tensor_q_network

MODALITIES = [("track", "car"), ("pixels", "track", "car")]


@pytest.mark.parametrize("modalities", MODALITIES, ids=["vector", "all"])
def test_act_writes_the_q_networks_entries_with_the_same_values(modalities):
    torch.manual_seed(0)
    model = make_srl_model(modalities)
    tensor_q = tensor_q_network(model.q_network)
    assert tensor_q is not None
    batch = random_transitions(8, modalities)
    expected = model.q_network(batch.clone())
    got = tensor_q.act(batch.clone())
    assert set(got.keys(True, True)) == set(expected.keys(True, True))
    for key in expected.keys(True, True):
        assert torch.equal(got[key], expected[key]), key
    assert torch.equal(tensor_q.values(batch), expected["action_value"])
    # The losses' Q-network gives the values of the embedding the batch holds; the acting one
    # encodes the observations, whatever embedding the batch holds.
    stale = batch.clone().set("embedding", torch.randn(8, 30))
    reading = tensor_q_network(reading_embedding(model.q_network))
    assert torch.equal(reading.values(stale), model.q_head.module(stale["embedding"]))
    assert torch.equal(tensor_q.values(stale), expected["action_value"])


def test_other_layouts_run_as_networks():
    model = make_srl_model(("track", "car"))
    stage, head, _ = model.q_network.module
    masked = QValueModule(spec=model.action_spec, action_mask_key="mask")
    assert tensor_q_network(TensorDictSequential(stage, head, masked)) is None
    assert tensor_q_network(TensorDictSequential(stage, head)) is None
    assert tensor_q_network(model.q_network, action_value_key="other_values") is None
