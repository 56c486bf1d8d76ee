p = np.array([03.0])
p
q = -p * 2 + ()
