import pytest
import torch

from tests.training.conftest import load_config
from torchrl_srl.training.validation import validate_config


@pytest.mark.parametrize(
    ("override", "message"),
    [
        ("rl.gamma=2.0", "rl.gamma=2.0: expected a number in [0, 1)"),
        ("rl.gamma=1.0", "rl.gamma=1.0: expected a number in [0, 1)"),
        ("optim.betas=[0.9,1.0]", "optim.betas=[0.9, 1.0]: expected two numbers in [0, 1)"),
        ("env.train_track=track9", "env.train_track: unknown track 'track9': expected one of"),
        ("srl.terms=[slowness,foo]", "unknown SRL term in srl.terms 'foo': expected one of"),
        ("init.model=/nonexistent.pt", "init.model='/nonexistent.pt': no such file"),
        ("model.embedding_dim=0", "model.embedding_dim=0: expected a positive int"),
        ("srl.probe=[nonsense]", "srl.probe=['nonsense']: expected terms of srl.terms"),
        ("buffer.capacity=10", "buffer.capacity (10) must be >= buffer.min_size (64)"),
        ("optim.lr=abc", "optim.lr='abc': expected a positive number"),
        ("seed=abc", "seed='abc': expected a non-negative int"),
        ("torchrl_fast_paths=maybe", "torchrl_fast_paths='maybe': expected true or false"),
        ("device=nonsense", "device='nonsense': expected a torch device"),
        ("optim.betas=[0.9]", "optim.betas=[0.9]: expected two numbers in [0, 1)"),
        ("checkpoint.interval_minutes=0", "checkpoint.interval_minutes=0: expected a positive"),
        ("rl.epsilon=-0.1", "rl.epsilon=-0.1: expected a number in [0, 1]"),
        ("srl.qfix_actions=some", "srl.qfix_actions='some': expected one of ['all', 'taken']"),
        ("buffer.random_shift=-1", "buffer.random_shift=-1: expected an int in [0, 32)"),
        ("buffer.random_shift=32", "buffer.random_shift=32: expected an int in [0, 32)"),
        ("buffer.random_shift=1.5", "buffer.random_shift=1.5: expected an int in [0, 32)"),
        (
            "buffer.random_shift=4 env.modalities=[track,car]",
            "buffer.random_shift=4 shifts the camera's pixels, but env.modalities=['track', "
            "'car'] has no 'pixels'",
        ),
    ],
)
def test_a_bad_value_is_one_error_naming_key_value_and_expectation(override, message):
    cfg = load_config("alt_torcs", "budget=smoke", *override.split())
    with pytest.raises(ValueError) as error:
        validate_config(cfg)
    assert message in str(error.value)


@pytest.mark.skipif(torch.cuda.is_available(), reason="needs a machine without CUDA")
def test_cuda_without_cuda_is_named():
    with pytest.raises(ValueError, match="device='cuda': CUDA is not available"):
        validate_config(load_config("rl_torcs", "device=cuda"))


def test_the_shipped_configs_are_valid():
    for recipe in ("rl_torcs", "sim_torcs", "alt_torcs"):
        validate_config(load_config(recipe))
        validate_config(load_config(recipe, "budget=smoke"))
