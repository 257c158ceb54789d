"""Building blocks shared by the learners: networks, replay buffer, optimisers, torch runtime."""
