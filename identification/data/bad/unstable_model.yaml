# A well-formed model that fails Assumption 1 (safeqp verify exits 1): A is not Hurwitz.
name: unstable
A: [[0.5]]
B: [[1]]
C: [[1]]
