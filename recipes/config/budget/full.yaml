# @package _global_
# Env steps per training run (ours: the paper's text gives no total; this leaves room for
# 30 evaluations at its 10^4-step interval).
total_steps: 300000
