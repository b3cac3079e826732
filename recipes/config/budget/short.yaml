# @package _global_
# The largest budget at which one run of the slowest variant (alt with pixels, track and car)
# finishes within ~2 hours on one core of the 2-vCPU dev VM, so that two runs at a time fit a
# working period. Measured on 2026-12-17 (docs/benchmarks.md, "Run cost per budget"), threads=1:
# 0.054 CPU-s per training env step after warm-up, 0.0064 per evaluation step; 100k steps are
# 1.5 h of training plus 10 evaluations of 3 x 2000 steps (6 min): ~1.6 h. Else as budget=full.
total_steps: 100000
