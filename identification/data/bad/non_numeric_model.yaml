# Bad model file (safeqp verify): a non-numeric entry in B.
A: [[-1]]
B: [[one]]
C: [[1]]
