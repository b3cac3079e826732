# The campaigns results/README.md shows, in order: a report folder (relative to results/), a
# title, the name of README.md's block that shows its IQM table and claims (optional), and
# reports of the grid's first seeds, made while later seeds ran (optional: a table of how each
# claim's checks moved as seeds were added).
# After a report changes: python -m torchrl_srl.experiments.results_doc
campaigns:
  - report: fig3-torcs-40k
    title: "Fig. 3 on real TORCS with range finders and speeds (no camera)"
    readme: fig3-torcs-40k
    earlier: [fig3-torcs-40k/seeds-2, fig3-torcs-40k/seeds-3]
  - report: fig5-torcs-40k
    title: "Fig. 5 on real TORCS: the ablation, range finders and speeds (no camera)"
    earlier: [fig5-torcs-40k/seeds-1, fig5-torcs-40k/seeds-2]
  - report: fig4-torcs-40k
    title: "Fig. 4 on real TORCS: sample reuse K = 8, 16, 32, range finders and speeds (no camera)"
  - report: dynamic-torcs-40k
    title: "Dynamic loss scaling on real TORCS, range finders and speeds (no camera)"
  - report: fig3-short/seeds-2
    title: "Fig. 3 on the stand-in with all three sensors"
    readme: fig3-short
