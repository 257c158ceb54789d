"""Checkpoint storage shared by every floor (controllers' CNP-B planner, agents, the league):
atomic safetensors + JSON files, frozen configs as JSON, optimiser state without pickle."""
