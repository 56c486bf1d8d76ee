x = 5
ret_val = (1 < x < 10, x is None, x is not None, 'a' in 'cat', 3 not in [1, 2], not x, x if x else -x)
