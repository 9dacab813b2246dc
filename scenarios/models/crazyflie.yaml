# The identified Crazyflie 2.0 velocity loop of the paper (Sec. VI-A, SPEC section 4):
# input v* (m/s, x and y), output the actual velocity v = C z (m/s), 8 states in four
# damped oscillatory modes. With these rounded coefficients C A^-1 B = -I holds to
# about 1e-3 (spectral norm |I + C A^-1 B| = 1.06e-3), inside the default dc_gain_tolerance 5e-3.
name: crazyflie
A:
  - [-1.58,  2.92,  0,     0,     0,     0,     0,     0   ]
  - [-2.92, -1.58,  0,     0,     0,     0,     0,     0   ]
  - [ 0,     0,    -2.68,  7.18,  0,     0,     0,     0   ]
  - [ 0,     0,    -7.18, -2.68,  0,     0,     0,     0   ]
  - [ 0,     0,     0,     0,    -2.56,  6.86,  0,     0   ]
  - [ 0,     0,     0,     0,    -6.86, -2.56,  0,     0   ]
  - [ 0,     0,     0,     0,     0,     0,    -2.14,  3.71]
  - [ 0,     0,     0,     0,     0,     0,    -3.71, -2.14]
B:
  - [1.65, 0   ]
  - [0.65, 0   ]
  - [1.5,  0   ]
  - [0.92, 0   ]
  - [0,    1.58]
  - [0,    0.84]
  - [0,    1.51]
  - [0,   -2.29]
C:
  - [0.78, -1.98,  0,     0,    2.13, 2.41,  0,     0   ]
  - [0,     0,    -2.2,  -2.82, 0,    0,    -1.51, -0.99]
