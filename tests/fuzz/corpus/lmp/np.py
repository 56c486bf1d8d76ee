a = np.array([1, 2, 3])
b = np.ones(3)
ret_val = [np.dot(a, b), np.cross(a, b), np.linalg.norm(a - b), np.clip(a, 0, 2), np.argmax(a), a.mean()]
