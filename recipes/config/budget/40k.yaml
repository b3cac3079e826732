# @package _global_
# The real-TORCS campaign's budget (range finders + speeds, no camera): the first at which the
# training curves have flattened. Measured on 2026-12-17 (results/torcs-budget-60k/): rl and alt
# on g-track-1 reach ~20 reward/step by 30-40k env steps and stay there up to 60k. Four
# evaluations at the 10^4-step interval. Else as budget=full.
total_steps: 40000
