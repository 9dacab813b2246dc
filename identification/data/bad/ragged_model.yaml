# Bad model file (safeqp verify): row 1 of A is short.
A:
  - [-1, 0]
  - [0]
B: [[1], [0]]
C: [[1, 0]]
