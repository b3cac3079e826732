"""CompleteStepMixin: the same step_mdp and rollout as TorchRL's, no completion pass unless
type-checking, and a rollout that keeps no Python object of a step alive."""

import gc
import inspect

import pytest
import torch
from tensordict import LazyStackedTensorDict, is_tensor_collection
from torchrl.data import Categorical, Composite, Unbounded
from torchrl.envs import EnvBase
from torchrl.envs.utils import _StepMDP, check_env_specs

from tests.envs.tensordicts import same_entries
from torchrl_srl.envs.fastpath import CompleteStepMixin


class ToyEnv(CompleteStepMixin, EnvBase):
    """A flat and a nested observation, reward, and all three done flags, in any batch shape."""

    def __init__(self, batch_size=(), deep=False, reward_dtype=torch.float32, episode=0):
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
        self.episode = episode  # > 0: done every `episode` steps, in turn for each batch entry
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
        if self.episode and self.count % self.episode == 0:
            flags = torch.zeros(self.batch_size.numel(), 1, dtype=torch.bool)
            flags[(self.count // self.episode) % flags.shape[0]] = True
            flags = flags.reshape(*self.batch_size, 1)
            out.update({"done": flags, "terminated": flags.clone()})
        return out

    def _set_seed(self, seed):
        pass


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


def torchrl_and_ours(env, *args, **kwargs):
    """The same rollout through TorchRL's EnvBase.rollout and through the mixin's."""
    results = []
    for rollout in (EnvBase.rollout, type(env).rollout):
        env.count = 0
        torch.manual_seed(0)
        results.append(rollout(env, *args, **kwargs))
    return results


def assert_same_rollout(expected, result):
    assert type(result) is type(expected)
    assert list(result.keys(True)) == list(expected.keys(True))
    assert (result.batch_size, result.names, result.device) == (
        expected.batch_size,
        expected.names,
        expected.device,
    )
    for key in expected.keys(True):
        want, got = expected.get(key), result.get(key)
        if is_tensor_collection(want):
            assert got.batch_size == want.batch_size, key
        else:
            assert (got.dtype, got.shape) == (want.dtype, want.shape), key
            assert got.is_contiguous() and torch.equal(got, want), key


@pytest.mark.parametrize("batch_size", [(), (3,)])
@pytest.mark.parametrize("break_when_any_done", [True, False])
@pytest.mark.parametrize("steps", [1, 40, 150])  # 150: the recording's capacity doubles twice
def test_rollout_is_torchrls(batch_size, break_when_any_done, steps):
    env = ToyEnv(batch_size, episode=17)

    def policy(td):
        td.set("action", env.action_spec.rand())
        td.set(("aux", "value"), torch.ones(*env.batch_size, 2))  # a policy's own entries
        return td

    expected, result = torchrl_and_ours(env, steps, policy, break_when_any_done=break_when_any_done)
    assert_same_rollout(expected, result)
    if break_when_any_done and steps > 16:
        assert result.shape[-1] == 16  # stopped at the first done (the reset was observation 1)


def test_rollout_without_policy_and_from_a_given_tensordict_is_torchrls():
    env = ToyEnv((2,), episode=5)
    expected, result = torchrl_and_ours(env, 30, break_when_any_done=False)
    assert_same_rollout(expected, result)
    start, count = env.reset(), env.count
    results = []
    for rollout in (EnvBase.rollout, type(env).rollout):
        env.count = count
        torch.manual_seed(0)
        results.append(rollout(env, 12, auto_reset=False, tensordict=start.clone()))
    assert_same_rollout(*results)


@pytest.mark.parametrize("return_contiguous", [False, True])
def test_a_step_of_another_structure_gives_what_torchrl_gives(return_contiguous):
    env = ToyEnv((2,))

    def policy(td):
        td.set("action", env.action_spec.rand())
        if env.count >= 5:  # from the fifth step on, one more entry
            td.set("late", torch.zeros(*env.batch_size, 1))
        return td

    if return_contiguous:  # TorchRL cannot stack them densely: neither can the mixin
        for rollout in (EnvBase.rollout, type(env).rollout):
            env.count = 0
            with pytest.raises(RuntimeError, match="exclusive"):
                rollout(env, 9, policy, return_contiguous=True)
        return
    expected, result = torchrl_and_ours(env, 9, policy, return_contiguous=False)
    assert isinstance(result, LazyStackedTensorDict)
    assert type(result) is type(expected) and result.batch_size == expected.batch_size
    for step in range(9):
        want, got = expected[..., step], result[..., step]
        assert set(got.keys(True, True)) == set(want.keys(True, True))
        assert (got == want).all()


def test_rollout_options_it_does_not_record_run_torchrls_loop():
    env = ToyEnv((2,))
    seen = []
    result = env.rollout(6, callback=lambda env, td: seen.append(td), break_when_any_done=False)
    assert len(seen) == 5 and result.shape == (2, 6)  # TorchRL calls back after all but the last
    expected, result = torchrl_and_ours(env, 6, set_truncated=True, break_when_any_done=False)
    assert_same_rollout(expected, result)
    assert result["next", "truncated"][:, -1].all()


def test_rollout_signature_is_torchrls():
    def parameters(function):
        return [
            (p.name, p.kind, p.default) for p in inspect.signature(function).parameters.values()
        ]

    assert parameters(CompleteStepMixin.rollout) == parameters(EnvBase.rollout)


def test_rollout_keeps_no_python_object_of_a_step_alive():
    """TorchRL's rollout keeps every step's tensordict until it stacks them, which makes Python's
    garbage collector run full collections over everything imported; the mixin's keeps none."""
    env = ToyEnv((), episode=50)
    counts = {}

    def policy(td):
        if env.count in (20, 220):
            counts[env.count] = len(gc.get_objects())
        td.set("action", env.action_spec.rand())
        return td

    enabled = gc.isenabled()
    gc.disable()  # every object a step leaves behind stays visible
    try:
        for rollout in (EnvBase.rollout, type(env).rollout):
            env.count = 0
            rollout(env, 300, policy, break_when_any_done=False)
            per_step = (counts[220] - counts[20]) / 200
            if rollout is EnvBase.rollout:
                assert per_step > 5  # the baseline this test means: TorchRL's keeps ~10 here
            else:
                assert per_step < 0.5, per_step
    finally:
        if enabled:
            gc.enable()


@pytest.mark.parametrize("case", ["plain", "preset next", "locked", "partial"])
def test_step_gives_what_envbase_step_gives(case):
    env = ToyEnv((2,), episode=3)
    td = env.reset().set("action", env.action_spec.rand())
    if case == "preset next":
        td.set(("next", "preset"), torch.ones(2, 1))
    if case == "partial":
        td.set("_step", torch.tensor([True, False]))
    results = []
    for step in (EnvBase.step, type(env).step):
        env.count = 5
        given = td.clone()
        if case == "locked":
            given.lock_()
        try:
            results.append(step(env, given))
        except RuntimeError as error:
            results.append(str(error))
    expected, result = results
    if case == "locked":  # EnvBase.step cannot set "next" in a locked tensordict: same error
        assert isinstance(expected, str) and result == expected
        return
    assert list(result.keys(True, True)) == list(expected.keys(True, True))
    assert (result == expected).all()
    assert result.is_locked == expected.is_locked


def test_a_policy_output_requiring_grad_keeps_its_graph_as_in_torchrls_rollout():
    env = ToyEnv((2,))
    weight = torch.ones(3, requires_grad=True)

    def requiring_grad_from(start):
        def policy(td):
            td.set("action", env.action_spec.rand())
            # as an nn policy run outside no_grad would
            td.set("value", td["obs"] * (weight if env.count >= start else weight.detach()))
            return td

        return policy

    for start in (1, 3):  # requiring grad from the first step, or from the third on
        env.count = 0
        result = env.rollout(6, requiring_grad_from(start), break_when_any_done=False)
        assert result["value"].requires_grad
        result["value"].sum().backward()
        assert weight.grad is not None and weight.grad.abs().sum() > 0
        weight.grad = None
