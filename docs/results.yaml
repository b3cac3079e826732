# The campaigns docs/results.md shows, in order: a report folder (relative to docs/) and a title.
# After a report changes: python -m torchrl_srl.experiments.results_doc
campaigns:
  - report: ../results/fig3-torcs-40k
    title: "Fig. 3 on real TORCS with range finders and speeds (no camera)"
  - report: ../results/fig3-short/seeds-2
    title: "Fig. 3 on the stand-in with all three sensors"
