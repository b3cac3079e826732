# @package _global_
# The largest budget at which one run of the slowest variant (alt with pixels, track and car)
# finishes within ~2 hours on one core of the 2-vCPU dev VM, so that two runs at a time fit a
# working period. Measured on 2026-12-17 (docs/benchmarks.md, "Run cost per budget"): alt with
# pixels costs 0.054 CPU-s per env step after warm-up (threads=1), so 100k steps are ~1.5 h
# of training plus ten evaluations (3 x 2000 steps each). Everything else as the full budget.
total_steps: 100000
