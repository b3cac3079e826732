"""The vector encoders run their layers as functions: the same numbers as the module calls."""

import pytest
import torch
from torch import nn

from torchrl_srl.envs.normalisation import normalise_car, normalise_track
from torchrl_srl.envs.specs import random_transitions
from torchrl_srl.modules import CarEncoder, MultimodalEncoder, TrackEncoder


@pytest.mark.parametrize(
    ("encoder", "normalise", "width"),
    [(TrackEncoder, normalise_track, 19), (CarEncoder, normalise_car, 5)],
    ids=["track", "car"],
)
@pytest.mark.parametrize("dtype", [torch.float32, torch.float64])
def test_vector_encoders_equal_their_layers_module_calls_bitwise(encoder, normalise, width, dtype):
    torch.manual_seed(0)
    module = encoder().to(dtype)
    readings = torch.rand(16, width, dtype=dtype) * 100
    assert torch.equal(module(readings), nn.Sequential.forward(module, normalise(readings)))


@pytest.mark.parametrize("dtype", [torch.float32, torch.float64])
def test_normalise_car_divides_by_the_scales_in_the_readings_dtype(dtype):
    car = torch.rand(4, 5, dtype=dtype) * 100
    scale = torch.tensor([50.0, 150.0, 150.0, 150.0, 150.0], dtype=dtype)
    assert normalise_car(car).dtype == dtype
    assert torch.equal(normalise_car(car), car / scale)


def test_an_encoder_set_by_assignment_is_the_one_that_encodes():
    encoder = MultimodalEncoder(("track", "car"))
    batch = random_transitions(4, ("track", "car"))
    encoder.car = CarEncoder()
    expected = (encoder.track(batch["track"]) + encoder.car(batch["car"])) / 2
    assert torch.equal(encoder(batch)["embedding"], expected)
