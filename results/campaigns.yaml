# The campaigns results/README.md shows, in order: a report folder (relative to results/), a
# title, and the name of README.md's block that shows its IQM table and claims (optional).
# After a report changes: python -m torchrl_srl.experiments.results_doc
campaigns:
  - report: fig3-torcs-40k/seeds-3
    title: "Fig. 3 on real TORCS with range finders and speeds (no camera)"
    readme: fig3-torcs-40k
  - report: fig3-short/seeds-2
    title: "Fig. 3 on the stand-in with all three sensors"
    readme: fig3-short
