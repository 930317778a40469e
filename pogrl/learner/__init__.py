"""Algorithms as update functions on typed batches; rollout batches; run artefacts."""
