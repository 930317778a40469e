"""The robot actor: one robot (or a perturbed simulator standing in for it) driven in real time."""
