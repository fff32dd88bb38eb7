"""Experiments whose results go into docs/ (each rerunnable with one command)."""
