"""The car model's behaviour, observed through the env (speeds, wheel spin, grip off the road)."""

import pytest
import torch
from tensordict import TensorDict

from torchrl_srl.envs import ProceduralRacingEnv
from torchrl_srl.envs.procedural import CarParams

WHEEL_RADIUS_M = CarParams().wheel_radius_m


def _drive(env, action, steps):
    for _ in range(steps):
        td = TensorDict(action=torch.full(env.batch_size, action), batch_size=env.batch_size)
        obs = env.step(td)["next"]
    return obs


def test_throttle_spins_the_driven_rear_wheels_faster_than_the_front(stadium):
    env = ProceduralRacingEnv(stadium, batch_size=1, pixels=False)
    env.place_cars(50.0)
    car = _drive(env, 4, 10)["car"][0]  # (0, 0.6) from standstill for 1 s
    speed, front, rear = car[0].item(), car[1:3], car[3:5]
    assert speed > 3.0
    assert (rear > front).all()
    assert front.mean().item() == pytest.approx(speed / WHEEL_RADIUS_M, rel=0.05)


def test_braking_slows_the_wheels_below_rolling_and_locks_them_on_low_grip(stadium):
    env = ProceduralRacingEnv(stadium, batch_size=2, pixels=False, runoff_m=20.0)
    # On the road, and on the verge (d_c = 2, a wide run-off), where grip is much lower.
    env.place_cars(50.0, track_pos=torch.tensor([0.0, 2.0]), speed_mps=40.0)
    car = _drive(env, 5, 2)["car"]  # (0, -0.8)
    speed, wheels = car[:, :1], car[:, 1:]
    assert (speed > 20.0).all() and (speed < 40.0).all()
    rolling = speed / WHEEL_RADIUS_M
    assert (wheels[0] < 0.8 * rolling[0]).all()  # slipping
    assert (wheels[1] < 0.1 * rolling[1]).all()  # locked


def test_steering_left_makes_the_outer_right_wheels_turn_faster(stadium):
    env = ProceduralRacingEnv(stadium, batch_size=1, pixels=False)
    env.place_cars(50.0, speed_mps=15.0)
    car = _drive(env, 1, 3)["car"][0]  # (0.5, 0.2): left
    front_right, front_left = car[1].item(), car[2].item()
    assert front_right > front_left


def test_the_car_is_much_slower_off_the_road(stadium):
    env = ProceduralRacingEnv(
        stadium, batch_size=2, pixels=False, rules=None, start_noise=False, runoff_m=20.0
    )
    # Same start speed on the road (d_c = 0) and on the verge (d_c = 2.5), full throttle, 3 s.
    env.place_cars(0.0, track_pos=torch.tensor([0.0, 2.5]), speed_mps=35.0)
    speed = _drive(env, 4, 30)["state", "speed_mps"].flatten()
    assert speed[0].item() > 40.0  # still accelerating on the road
    assert speed[1].item() < 32.0  # grass drag wins off it (top speed there ~30 m/s)
    assert speed[0].item() - speed[1].item() > 10.0


def test_understeer_widens_the_turn_at_speed(stadium):
    env = ProceduralRacingEnv(stadium, batch_size=2, pixels=False)
    env.place_cars(20.0, speed_mps=torch.tensor([8.0, 30.0]))
    start = env._car.heading.clone()
    _drive(env, 1, 5)  # (0.5, 0.2) for 0.5 s
    turned = (env._car.heading - start).tolist()
    # Heading change per metre travelled (the path's curvature) is smaller at speed.
    travelled = [8.0 * 0.5, 30.0 * 0.5]
    assert turned[1] / travelled[1] < 0.5 * turned[0] / travelled[0]
