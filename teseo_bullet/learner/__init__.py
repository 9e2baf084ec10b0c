"""learner layer."""
