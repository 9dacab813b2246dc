# Bad model file (safeqp verify): B has 2 rows for a 1-state A.
A: [[-1]]
B: [[1], [2]]
C: [[1]]
