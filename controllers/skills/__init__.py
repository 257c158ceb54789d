"""The motor skills every player acts through (the scripted baseline and learned agents alike):
the puck tracker, end-effector paths, the fast-posture table, the joint QP, the skills that
plan paths (`motor`) and the option-driven low level over them (`controller`)."""
