"""Simulate family: the verified trajectory executed in closed loop in a physics engine (#25)."""
