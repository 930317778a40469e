"""Environment stepping: tasks, observation models, history window, acting policy, chunk adder."""
