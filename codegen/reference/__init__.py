"""The independent references the tests compare with: the control laws written again with numpy
and numeric Pinocchio, and the closed loop in Python to the runtime's contract."""
