a, (b, [c, d]) = 1, (2, [3, 4])
a, b = b, a
ret_val = (a, b, c, d)
