"""DrQ's random shift: each image is its edge-padded self cropped at a random offset."""

import pytest
import torch
import torch.nn.functional as F
from tensordict import TensorDict
from torchrl.data import LazyTensorStorage, TensorDictReplayBuffer

from torchrl_srl.envs.augmentation import RandomShift, random_shift


def _offset(image: torch.Tensor, source: torch.Tensor, pad: int) -> tuple[int, int] | None:
    """(dy, dx) such that ``image`` is ``source`` shifted by it with replicated edges."""
    padded = F.pad(source[None], (pad,) * 4, mode="replicate")[0]
    size = source.shape[-1]
    for y in range(2 * pad + 1):
        for x in range(2 * pad + 1):
            if torch.equal(padded[:, y : y + size, x : x + size], image):
                return y - pad, x - pad
    return None


def test_each_image_is_its_padded_self_cropped_at_an_offset_of_at_most_pad():
    torch.manual_seed(0)
    # Distinct pixel values, so that one offset alone reproduces a shifted image.
    source = torch.arange(3 * 12 * 12, dtype=torch.int32).reshape(3, 12, 12)
    images = source.expand(2, 400, 3, 12, 12)  # leading dims kept
    shifted = random_shift(images, pad=2)
    assert shifted.shape == images.shape and shifted.dtype == images.dtype
    offsets = [_offset(image, source, 2) for image in shifted.reshape(-1, 3, 12, 12)]
    assert None not in offsets
    # Every offset in [-2, 2]^2 is drawn (800 draws of 25), the extremes included.
    assert set(offsets) == {(dy, dx) for dy in range(-2, 3) for dx in range(-2, 3)}


def test_uint8_frames_stay_uint8_and_pad_zero_changes_nothing():
    frames = torch.randint(0, 256, (4, 3, 64, 64), dtype=torch.uint8)
    assert random_shift(frames, 3).dtype == torch.uint8
    assert random_shift(frames, 0) is frames


def test_a_replay_buffer_shifts_its_samples_not_its_storage_and_each_key_on_its_own():
    torch.manual_seed(0)
    frames = torch.randint(0, 256, (64, 3, 64, 64), dtype=torch.uint8)
    replay = TensorDictReplayBuffer(storage=LazyTensorStorage(64), transform=RandomShift(4))
    replay.extend(TensorDict({"pixels": frames, "next": {"pixels": frames.clone()}}, [64]))
    batch = replay.sample(32)
    assert torch.equal(replay.storage[:]["pixels"], frames)
    changed = (batch["pixels"] != batch["next", "pixels"]).flatten(1).any(1)
    assert changed.float().mean() > 0.8  # the same frame, shifted twice independently


@pytest.mark.parametrize("pad", [-1, 1.5, True])
def test_a_bad_pad_is_named(pad):
    with pytest.raises(ValueError, match=f"pad must be an int >= 0 \\(pixels\\), got {pad}"):
        RandomShift(pad)
