"""CompleteStepMixin: the same step_mdp as TorchRL's, and no completion pass unless type-checking."""

import pytest
import torch
from tensordict import LazyStackedTensorDict, is_tensor_collection
from torchrl.data import Categorical, Composite, Unbounded
from torchrl.envs import EnvBase
from torchrl.envs.utils import _StepMDP, check_env_specs

from torchrl_srl.envs.fastpath import CompleteStepMixin


class ToyEnv(CompleteStepMixin, EnvBase):
    """A flat and a nested observation, reward, and all three done flags, in any batch shape."""

    def __init__(self, batch_size=(), deep=False, reward_dtype=torch.float32):
        super().__init__(batch_size=torch.Size(batch_size))
        bs = self.batch_size
        nested = Composite(a=Unbounded((*bs, 1)), b=Unbounded((*bs, 2)), shape=bs)
        if deep:
            nested["deeper"] = Composite(c=Unbounded((*bs, 1)), shape=bs)
        self.observation_spec = Composite(obs=Unbounded((*bs, 3)), nested=nested, shape=bs)
        self.action_spec = Categorical(4, shape=bs)
        self.reward_spec = Unbounded((*bs, 1))
        flag = Categorical(2, shape=(*bs, 1), dtype=torch.bool)
        self.done_spec = Composite(
            done=flag, terminated=flag.clone(), truncated=flag.clone(), shape=bs
        )
        self.reward_dtype = reward_dtype
        self.count = 0

    def _observation(self):
        bs = self.batch_size
        self.count += 1
        fill = float(self.count)
        out = self.full_observation_spec.zero().apply(lambda x: x + fill)
        no = torch.zeros((*bs, 1), dtype=torch.bool)
        out.update({"done": no, "terminated": no.clone(), "truncated": no.clone()})
        return out

    def _reset(self, tensordict=None, **kwargs):
        return self._observation()

    def _step(self, tensordict):
        out = self._observation()
        out.set("reward", torch.ones((*self.batch_size, 1), dtype=self.reward_dtype))
        return out

    def _set_seed(self, seed):
        pass


def same_entries(a, b):
    assert set(a.keys(True, True)) == set(b.keys(True, True))
    for key in a.keys(True, True):
        assert a.get(key) is b.get(key), key
    for key in a.keys(True):
        if is_tensor_collection(a.get(key)):
            assert type(a.get(key)) is type(b.get(key)), key
    assert (a.batch_size, a.device, a.names) == (b.batch_size, b.device, b.names)


@pytest.mark.parametrize("batch_size", [(), (3,)])
def test_specs_pass_check_env_specs(batch_size):
    check_env_specs(ToyEnv(batch_size), seed=0)


@pytest.mark.parametrize("batch_size", [(), (3,)])
def test_step_mdp_is_torchrls_with_extra_root_nested_and_next_entries(batch_size):
    env = ToyEnv(batch_size)
    reference = _StepMDP(env, exclude_action=False)
    bs = env.batch_size
    td = env.reset()
    for step in range(3):
        td.set("action", env.action_spec.rand())
        td.set("extra", torch.ones(*bs, 2))  # a policy's own entries
        td.set(("aux", "value"), torch.zeros(*bs, 1))
        td.set(("nested", "probe"), torch.zeros(*bs, 1))
        if step == 1:  # a preset "next" entry that is not an observation stays behind
            td.set(("next", "nested", "preset"), torch.zeros(*bs, 1))
            td.set(("next", "other"), torch.zeros(*bs, 1))
        stepped = env.step(td)
        expected = reference(stepped)
        td = env._step_mdp(stepped)
        same_entries(td, expected)
        assert ("nested", "preset") not in td.keys(True) and "other" not in td.keys()
        assert (
            td["nested"] is not stepped["nested"] and td["nested"] is not stepped["next", "nested"]
        )
        assert td["aux"] is not stepped["aux"]


def test_other_structures_go_to_torchrls_step_mdp():
    env = ToyEnv((2,))
    td = env.reset().set("action", env.action_spec.rand())
    stepped = env.step(td)
    lazy = LazyStackedTensorDict.lazy_stack(list(stepped.unbind(0)), 0)
    expected = _StepMDP(env, exclude_action=False)(lazy)
    result = env._step_mdp(lazy)
    assert isinstance(result, LazyStackedTensorDict)
    assert (result == expected).all()
    # Specs nested more than one level deep: TorchRL's step_mdp itself.
    assert isinstance(ToyEnv(deep=True)._step_mdp, _StepMDP)


def test_completion_pass_runs_only_with_type_checks():
    env = ToyEnv(reward_dtype=torch.float64)
    td = env.reset().set("action", env.action_spec.rand())
    assert env.step(td)["next", "reward"].dtype == torch.float64  # skipped: nothing checked
    env.run_type_checks = True
    with pytest.raises(TypeError, match=r"reward\.dtype"):
        env.step(td)
