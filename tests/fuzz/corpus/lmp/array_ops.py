p = np.array([1.0, 2.0, 3.0])
p[0] += 1
q = -p * 2 + 1 / p - p // 2 % 3
ret_val = q.tolist()
