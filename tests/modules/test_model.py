import itertools

import pytest
import torch
from tensordict import TensorDict
from tensordict.nn import TensorDictSequential

from torchrl_srl.envs.actions import NUM_ACTIONS
from torchrl_srl.envs.constants import OBSERVATION_KEYS
from torchrl_srl.envs.normalisation import normalise_car, normalise_track
from torchrl_srl.envs.specs import random_transitions as transitions
from torchrl_srl.modules import (
    AffineHead,
    EncoderStage,
    MultimodalEncoder,
    PixelEncoder,
    ReuseEmbedding,
    downsample_pixels,
    make_srl_model,
    reading_embedding,
)

SUBSETS = [s for r in range(1, 4) for s in itertools.combinations(OBSERVATION_KEYS, r)]


@pytest.mark.parametrize("modalities", SUBSETS, ids="+".join)
def test_any_subset_of_modalities_embeds_and_acts(modalities):
    model = make_srl_model(modalities)
    td = transitions(3, modalities)
    model.transition_encoder(td)
    assert td["embedding"].shape == (3, 30)
    assert td["next", "embedding"].shape == (3, 30)
    acted = model.q_network(td.exclude("embedding", "next"))
    assert acted["action"].shape == (3,)
    assert acted["action_value"].shape == (3, NUM_ACTIONS)
    assert set(model.decoders) == {m for m in ("pixels", "track") if m in modalities}


def test_embedding_is_the_mean_of_the_present_modalities():
    model = make_srl_model(("track", "car"))
    td = transitions(5, ("track", "car"))
    model.encoder(td)
    encoders = model.encoder.encoders
    expected = (encoders["track"](td["track"]) + encoders["car"](td["car"])) / 2
    torch.testing.assert_close(td["embedding"], expected)
    # The encoders see the normalised readings.
    torch.testing.assert_close(
        encoders["track"](td["track"]),
        torch.nn.Sequential.forward(encoders["track"], normalise_track(td["track"])),
    )
    torch.testing.assert_close(
        encoders["car"](td["car"]),
        torch.nn.Sequential.forward(encoders["car"], normalise_car(td["car"])),
    )


def test_transition_encoder_embeds_obs_and_next_obs_in_one_call_equal_to_separate_calls():
    model = make_srl_model()
    td = transitions(4)
    calls = []
    model.encoder.encoders["pixels"].register_forward_hook(lambda *a: calls.append(1))
    model.transition_encoder(td)
    assert len(calls) == 1
    root = model.encoder(td.exclude("embedding", "next").clone())["embedding"]
    following = model.encoder(td["next"].exclude("embedding").clone())["embedding"]
    # Per-sample normalisation: a state's embedding does not depend on its batch-mates.
    torch.testing.assert_close(td["embedding"], root)
    torch.testing.assert_close(td["next", "embedding"], following)


def test_pixel_encoder_is_nature_dqn_without_final_fc_and_works_on_one_observation():
    encoder = PixelEncoder()
    convs = [m for m in encoder if isinstance(m, torch.nn.Conv2d)]
    assert [(c.out_channels, c.kernel_size[0], c.stride[0]) for c in convs] == [
        (32, 8, 4),
        (64, 4, 2),
        (64, 3, 1),
    ]
    assert encoder[-1].in_features == 64 * 4 * 4 and encoder[-1].out_features == 30
    pixels = torch.randint(0, 256, (3, 3, 64, 64), dtype=torch.uint8)
    batched = encoder(pixels)
    single = encoder(pixels[1])
    assert single.shape == (30,)
    torch.testing.assert_close(single, batched[1])


def test_affine_head_is_affine_in_the_concatenation_with_one_hot_actions():
    head = AffineHead([3, NUM_ACTIONS], 2, one_hot_inputs=[1])
    s = torch.randn(4, 3)
    a = torch.tensor([0, 5, 2, 2])
    one_hot = torch.nn.functional.one_hot(a, NUM_ACTIONS)
    expected = torch.cat([s, one_hot.float()], -1) @ head.weight.T + head.bias
    for action in (a, a[:, None], one_hot, one_hot.bool()):
        torch.testing.assert_close(head(s, action), expected)
    with pytest.raises(ValueError, match="integer indices"):
        head(s, a.float())
    with pytest.raises(ValueError, match="expected 2 inputs"):
        head(s)


def test_downsample_pixels_averages_2x2_blocks_of_the_normalised_image():
    pixels = torch.zeros(1, 3, 64, 64, dtype=torch.uint8)
    pixels[..., 0, 0] = 255  # one bright pixel in the first 2x2 block
    target = downsample_pixels(pixels)
    assert target.shape == (1, 3, 32, 32)
    assert target[0, :, 0, 0].tolist() == [0.25] * 3
    assert target.sum().item() == pytest.approx(0.75)


def test_the_acting_q_network_encodes_whatever_embedding_its_input_holds():
    model = make_srl_model(("car",))
    td = transitions(2, ("car",)).exclude("next")
    td["embedding"] = torch.full((2, 30), 7.0)  # e.g. the previous env step's, carried along
    assert type(model.q_network[0]) is EncoderStage
    out = model.q_network[0](td.clone(False))["embedding"]
    torch.testing.assert_close(out, model.encoder(td.exclude("embedding"))["embedding"])


def test_the_losses_q_network_shares_the_acting_ones_modules_and_parameter_names():
    model = make_srl_model(("track", "car"))
    reading = reading_embedding(model.q_network)
    assert reading[0].encoder is model.encoder and reading[1] is model.q_head
    assert list(reading.state_dict()) == list(model.q_network.state_dict())
    with pytest.raises(TypeError, match="EncoderStage"):
        reading_embedding(TensorDictSequential(model.encoder, model.q_head))


def test_reuse_embedding_reads_exactly_when_encoding_would_give_the_same():
    model = make_srl_model(("car",))
    reuse = reading_embedding(model.q_network)[0]
    assert isinstance(reuse, ReuseEmbedding)
    td = transitions(2, ("car",)).exclude("next")
    marker = torch.full((2, 30), 7.0, requires_grad=True)
    td["embedding"] = marker
    out = reuse(td.clone(False))["embedding"]
    assert out is marker  # live parameters: reused with its gradient
    params = TensorDict.from_module(reuse.encoder, as_module=True)
    with params.to_module(reuse.encoder):
        assert reuse(td.clone(False))["embedding"] is marker
    # Detached views of the live tensors, swapped in either way TorchRL losses do: reused detached.
    for preserve in (True, False):
        with params.data.to_module(reuse.encoder, preserve_module_state=preserve):
            out = reuse(td.clone(False))["embedding"]
        assert torch.equal(out, marker) and not out.requires_grad
    # Other parameter values (a target copy): re-encoded.
    for preserve in (True, False):
        with params.data.clone().to_module(reuse.encoder, preserve_module_state=preserve):
            out = reuse(td.clone(False))["embedding"]
        assert not torch.equal(out, marker)


def test_bad_model_inputs_give_clear_errors():
    with pytest.raises(ValueError, match="unknown modalities"):
        make_srl_model(("pixels", "lidar"))
    with pytest.raises(ValueError, match="at least one modality"):
        make_srl_model(())
    with pytest.raises(ValueError, match="cannot reconstruct"):
        make_srl_model(("track", "car"), reconstruct=("car",))
    encoder = MultimodalEncoder(("track",))
    with pytest.raises(KeyError, match="'track'"):
        encoder(TensorDict({"car": torch.zeros(2, 5)}, [2]))
    with pytest.raises(ValueError, match=r"trailing shape \(19,\)"):
        encoder(TensorDict({"track": torch.zeros(2, 18)}, [2]))
    pixels = MultimodalEncoder(("pixels",))
    with pytest.raises(ValueError, match="must be uint8"):
        pixels(TensorDict({"pixels": torch.zeros(2, 3, 64, 64)}, [2]))
