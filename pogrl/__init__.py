"""pogrl: reinforcement learning with guided observability (PO-GRL) as an actor-learner service."""

__version__ = "0.1.0"
