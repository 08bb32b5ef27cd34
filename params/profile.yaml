# The budget profile of the whole pipeline, read by every stage (scripts/run_notebook.py):
#   quick  (default) demonstrations -> every figure on 2 CPU cores in under an hour
#   paper  robomimic's dataset sizes, the paper's step budgets, 5 seeds (days on a CPU)
#   smoke  tiny; the test suite runs the whole pipeline with it
# Each profile keeps its files apart: data/<profile>, runs/<profile>, results/<profile>, figures/<profile>.
# Switch with `dvc exp run -S params/profile.yaml:profile=paper` or by editing this line.
profile: quick
