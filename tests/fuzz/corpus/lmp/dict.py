d = {'a': 1, (1, 2): [3]}
d['b'] = d.get('a', 0) + 1
for k in d:
    print(k, d[k])
ret_val = sorted([str(k) for_ in d]) if False else list(d.items())
