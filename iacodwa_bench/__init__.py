"""iacodwa_bench: the harness that measures the env and the planners (episode loop, statistics,
trials, figures, training, speed benchmarks and the reproduction of the article).

Layering: iacodwa_bench imports planners and iacodwa_gym; neither imports it.
"""
