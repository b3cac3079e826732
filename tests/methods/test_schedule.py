import pytest

from torchrl_srl.methods import UpdateSchedule


def test_paper_schedule_samples_each_experience_sixteen_times_in_expectation():
    schedule = UpdateSchedule(sample_reuse=16, batch_size=16)
    assert schedule.updates_for(250) == 250  # K * N / k with K = k


def test_fractional_updates_carry_over_so_the_ratio_is_exact():
    schedule = UpdateSchedule(sample_reuse=8, batch_size=16)
    counts = [schedule.updates_for(n) for n in (3, 3, 3, 3, 101)]
    assert counts == [1, 2, 1, 2, 50]  # 1.5 per 3 transitions; 50.5 leaves 0.5 owed
    assert 8 * (12 + 101) / 16 - sum(counts) == pytest.approx(0.5)


def test_state_round_trips():
    schedule = UpdateSchedule(sample_reuse=16, batch_size=48)
    schedule.updates_for(1)
    restored = UpdateSchedule(sample_reuse=16, batch_size=48)
    restored.load_state_dict(schedule.state_dict())
    assert restored.updates_for(2) == schedule.updates_for(2)


@pytest.mark.parametrize(("reuse", "batch"), [(-1, 16), (0, 16), (float("nan"), 16), (16, 0)])
def test_bad_values_are_named(reuse, batch):
    with pytest.raises(ValueError, match=r"sample_reuse|batch_size"):
        UpdateSchedule(sample_reuse=reuse, batch_size=batch)


def test_no_new_transitions_owe_no_update_and_a_negative_count_is_named():
    schedule = UpdateSchedule(sample_reuse=8, batch_size=16)
    assert schedule.updates_for(3) == 1  # 1.5: half an update owed
    assert schedule.updates_for(0) == 0
    assert schedule.state_dict() == {"owed": pytest.approx(0.5)}
    with pytest.raises(ValueError, match="num_new_transitions must be >= 0, got -1"):
        schedule.updates_for(-1)
